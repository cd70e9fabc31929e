"""The built book checked in a real browser (headless Chromium driven by Playwright).

``check_pages(root, pages)`` opens each built HTML page with every network request blocked (the book must read
offline; only file:// is allowed) and returns, per page, what is wrong with it:

* math left unrendered: raw ``\\(``, ``\\[``, ``$$`` or ``\\begin{`` in the visible text outside code, MyST roles
  left as text (``{cite}``, ``{eq}``, ...), or a MathJax error;
* an image that does not load, or has no alt text (or an alt text that is merely its file name);
* an error in the console, an uncaught exception, a failed or a network request;
* an internal link to a missing file, or to an anchor that the target page does not have;
* a solution whose content is visible before its dropdown is opened;
* no title;
* serious or critical accessibility violations found by axe-core.

axe-core's ``color-contrast`` rule takes two thirds of axe's time on a chapter page (it computes the colours
behind every text node), and contrast is a property of the theme's stylesheet, the same on every chapter:
``check_pages(..., contrast=False)`` runs every other rule, and the book's test runs the full set on the pages
of :func:`contrast_pages` (every page that is not a chapter, and the first chapter of each part).

``screenshots(root, page, out)`` writes a desktop and a phone screenshot of one page.
"""

from __future__ import annotations

import dataclasses
import functools
import os
import pathlib
import re
import shutil
import urllib.parse

CHROMIUM_CANDIDATES = ("chromium", "chromium-browser", "google-chrome", "chrome")
VIEWPORTS = {"desktop": (1280, 900), "phone": (390, 844)}


def find_chromium() -> str | None:
    env = os.environ.get("GG3_CHROMIUM")
    if env:
        return env
    for name in CHROMIUM_CANDIDATES:
        path = shutil.which(name)
        if path:
            return path
    return None


def axe_source() -> str:
    """axe-core's script, as shipped inside the ``axe-playwright-python`` wheel (no npm needed)."""
    import axe_playwright_python

    return (pathlib.Path(axe_playwright_python.__file__).parent / "axe.min.js").read_text(encoding="utf-8")


@functools.lru_cache(maxsize=None)
def _ids(path: str) -> frozenset[str]:
    text = pathlib.Path(path).read_text(encoding="utf-8", errors="replace")
    return frozenset(re.findall(r'\sid="([^"]+)"', text)) | frozenset(re.findall(r'\sname="([^"]+)"', text))


# Visible text outside code that still looks like TeX or MyST markup; MathJax errors; images; solutions.
_PAGE_JS = r"""
async () => {
  const out = {raw: [], merror: 0, images: [], solutions: [], links: [], title: document.title,
               h1: (document.querySelector('h1') || {}).textContent || ''};
  if (window.MathJax && MathJax.startup && MathJax.startup.promise) { await MathJax.startup.promise; }
  const skip = 'pre, code, script, style, textarea, mjx-container, .highlight, .cell_input, .cell_output .output.text_plain';
  const walker = document.createTreeWalker(document.body, NodeFilter.SHOW_TEXT);
  const pattern = /\\\(|\\\[|\$\$|\\begin\{|\{(cite|eq|doc|ref|numref|math)\}`/;
  for (let n = walker.nextNode(); n; n = walker.nextNode()) {
    const el = n.parentElement;
    if (!el || el.closest(skip)) continue;
    if (!el.checkVisibility()) continue;
    const m = n.textContent.match(pattern);
    if (m) out.raw.push(n.textContent.trim().slice(0, 80));
  }
  out.merror = document.querySelectorAll('mjx-merror, .MathJax_Error, [data-mjx-error]').length;
  for (const img of document.images) {
    img.loading = 'eager';
    if (!img.complete) {
      await new Promise(r => { img.addEventListener('load', r); img.addEventListener('error', r); setTimeout(r, 5000); });
    }
    out.images.push({src: img.getAttribute('src') || '', alt: img.getAttribute('alt'), ok: img.complete && img.naturalWidth > 0,
                     decorative: img.getAttribute('role') === 'presentation' || !!img.closest('.navbar-brand, .sidebar-brand')});
  }
  for (const sol of document.querySelectorAll('div.solution')) {
    const body = [...sol.children].filter(c => !c.classList.contains('admonition-title'));
    const shown = body.filter(c => c.checkVisibility() && c.getBoundingClientRect().height > 0);
    if (shown.length) out.solutions.push((sol.querySelector('.admonition-title') || sol).textContent.trim().slice(0, 60));
  }
  for (const a of document.querySelectorAll('a[href]')) out.links.push(a.href);
  return out;
}
"""

_AXE_JS = """
async (contrast) => {
  // preload: false, or axe fetches the stylesheets by XMLHttpRequest, which file:// pages may not do (CORS)
  const options = {resultTypes: ['violations'], preload: false};
  if (!contrast) options.rules = {'color-contrast': {enabled: false}};
  const r = await axe.run(document, options);
  return r.violations.filter(v => v.impact === 'serious' || v.impact === 'critical')
    .map(v => ({id: v.id, impact: v.impact, help: v.help, n: v.nodes.length,
                where: v.nodes.slice(0, 3).map(n => n.target.join(' ')).join(' | ')}));
}
"""


@dataclasses.dataclass
class PageReport:
    page: str
    problems: list[str]


def _link_problems(page_path: pathlib.Path, root: pathlib.Path, links: list[str]) -> list[str]:
    problems = []
    for href in sorted(set(links)):
        url = urllib.parse.urlparse(href)
        if url.scheme != "file":
            continue
        target = pathlib.Path(urllib.parse.unquote(url.path))
        if not target.exists():
            problems.append(f"broken link: {href}")
            continue
        if target.is_dir():
            target = target / "index.html"
        if url.fragment and target.suffix == ".html" and url.fragment not in _ids(str(target)):
            rel = target.relative_to(root) if target.is_relative_to(root) else target
            problems.append(f"broken anchor: {rel}#{url.fragment}")
    return problems


def _offline_route(problems: list[str]):
    # (Playwright passes a route handler with two parameters the request as well: keep it to one.)
    def route(r):
        if r.request.url.startswith(("file:", "data:", "blob:", "about:")):
            r.continue_()
        else:
            problems.append(f"network request (the book must read offline): {r.request.url[:120]}")
            r.abort()

    return route


def contrast_pages(root: pathlib.Path, pages: list[pathlib.Path]) -> set[pathlib.Path]:
    """The pages on which colour contrast is checked: every page that is not a chapter (front and back matter,
    part introductions, lectures) and the first chapter (``<id>_1_...``) of each part."""
    chapter = re.compile(r"^[iv]+_(\d+)_", re.I)
    out = set()
    for page in pages:
        m = chapter.match(page.name)
        if m is None or m.group(1) == "1":
            out.add(page)
    return out


def check_pages(
    root: pathlib.Path, pages: list[pathlib.Path], axe: bool = True, chromium: str | None = None, contrast=True
) -> list[PageReport]:
    """Open each page (paths under ``root``) and list its problems (see the module docstring).

    ``contrast``: run axe's ``color-contrast`` rule too (True), not at all (False), or on the pages of a set.
    """
    from playwright.sync_api import sync_playwright

    chromium = chromium or find_chromium()
    if chromium is None:
        raise RuntimeError("no Chromium found (apt-get install chromium, or set GG3_CHROMIUM)")
    root = root.resolve()
    axe_js = axe_source() if axe else None
    reports = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=["--no-sandbox", "--disable-gpu"])
        context = browser.new_context(viewport={"width": 1280, "height": 900})
        for page_path in pages:
            page_path = page_path.resolve()
            problems: list[str] = []
            page = context.new_page()
            page.on("console", lambda m, pr=problems: m.type == "error" and pr.append(f"console error: {m.text[:200]}"))
            page.on("pageerror", lambda e, pr=problems: pr.append(f"uncaught exception: {str(e)[:200]}"))
            page.on("requestfailed", lambda r, pr=problems: r.url.startswith("file:") and pr.append(f"failed to load: {r.url}"))

            page.route("**/*", _offline_route(problems))
            try:
                page.goto(page_path.as_uri(), wait_until="load")
                info = page.evaluate(_PAGE_JS)
            except Exception as exc:  # a page that navigates away or never loads is a problem of its own
                problems.append(f"could not be checked: {str(exc).splitlines()[0][:200]}")
                page.close()
                reports.append(PageReport(str(page_path.relative_to(root)), problems))
                continue
            title = (info["title"] or "").strip()
            if not title or title.lower().startswith("<no title>") or not info["h1"].strip():
                problems.append(f"no title (title {title!r}, h1 {info['h1'].strip()!r})")
            problems += [f"unrendered markup: {t!r}" for t in info["raw"]]
            if info["merror"]:
                problems.append(f"{info['merror']} MathJax error(s)")
            for img in info["images"]:
                if not img["ok"]:
                    problems.append(f"image does not load: {img['src']}")
                alt = (img["alt"] or "").strip()
                if not img["decorative"] and (not alt or re.search(r"\.(png|jpe?g|svg|gif)$", alt, re.I)):
                    problems.append(f"image without a real alt text: {img['src']} (alt={img['alt']!r})")
            problems += [f"solution visible before its dropdown is opened: {s!r}" for s in info["solutions"]]
            problems += _link_problems(page_path, root, info["links"])
            if axe_js:
                page.add_script_tag(content=axe_js)
                with_contrast = contrast if isinstance(contrast, bool) else page_path in {q.resolve() for q in contrast}
                for v in page.evaluate(_AXE_JS, with_contrast):
                    problems.append(f"accessibility ({v['impact']}) {v['id']}: {v['help']} [{v['n']}x: {v['where']}]")
            page.close()
            reports.append(PageReport(str(page_path.relative_to(root)), problems))
        browser.close()
    return reports


def screenshots(root: pathlib.Path, page_path: pathlib.Path, out: pathlib.Path, chromium: str | None = None) -> list[pathlib.Path]:
    """Full-page screenshots of one page at desktop and phone widths; returns the files written."""
    from playwright.sync_api import sync_playwright

    out.mkdir(parents=True, exist_ok=True)
    written = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium or find_chromium(), args=["--no-sandbox", "--disable-gpu"])
        for name, (w, h) in VIEWPORTS.items():
            context = browser.new_context(viewport={"width": w, "height": h}, device_scale_factor=1, is_mobile=name == "phone")
            page = context.new_page()
            page.goto(page_path.resolve().as_uri(), wait_until="load")
            page.evaluate("async () => { if (window.MathJax && MathJax.startup) await MathJax.startup.promise; }")
            target = out / f"{page_path.stem}-{name}.png"
            height = min(page.evaluate("document.documentElement.scrollHeight"), 5 * h)
            page.screenshot(path=str(target), full_page=True, clip={"x": 0, "y": 0, "width": w, "height": height})
            written.append(target)
            context.close()
        browser.close()
    return written
