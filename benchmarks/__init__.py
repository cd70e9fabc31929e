"""Side-by-side benchmarks: our jitted, batched functions against the library a user would otherwise pick."""
