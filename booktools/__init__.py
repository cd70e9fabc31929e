"""The book's own machinery (not part of the ``gems`` library): claims ledgers, chapter manifests, the
per-chapter test budget and the Sphinx additions the build uses."""
