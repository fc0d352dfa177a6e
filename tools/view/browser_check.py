"""`morphoseg view` pages in a real headless browser (Debian's chromium, driven by playwright).

For each page: it loads from a file URL with the network off and no request leaves the file, it
draws (the canvas is not blank and the regions' colours are on it), a real mouse click on a
region shows that region's id, and nothing is logged as an error. With --time MESH it only
measures how long a page for MESH takes from navigation to the first frame (README numbers).

    python tools/view/browser_check.py --morphoseg target/debug/morphoseg
    python tools/view/browser_check.py --morphoseg target/release/morphoseg --time big.ply
"""

from __future__ import annotations

import argparse
import colorsys
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from playwright.sync_api import Page, sync_playwright

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM = "/usr/bin/chromium"
# Software WebGL: the CI machine has no GPU.
ARGS = ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]

# Reads the drawn canvas back (preserveDrawingBuffer keeps the last frame) and counts pixels:
# not background, and near each region's hue.
CANVAS_PIXELS = """(panel) => {
  const canvas = document.querySelector('#panel-' + panel + ' canvas');
  const copy = document.createElement('canvas');
  copy.width = canvas.width; copy.height = canvas.height;
  const context = copy.getContext('2d');
  context.drawImage(canvas, 0, 0);
  const data = context.getImageData(0, 0, copy.width, copy.height).data;
  const pixels = [];
  for (let i = 0; i < data.length; i += 4 * 7) pixels.push([data[i], data[i + 1], data[i + 2]]);
  return pixels;
}"""


def hue_saturation(rgb: tuple[int, int, int] | list[int]) -> tuple[float, float]:
    h, _, s = colorsys.rgb_to_hls(*(c / 255 for c in rgb))
    return h, s


def hex_rgb(text: str) -> tuple[int, int, int]:
    return int(text[1:3], 16), int(text[3:5], 16), int(text[5:7], 16)


def page_data(html: Path) -> dict:
    text = html.read_text()
    start = text.index('id="morphoseg-data">') + len('id="morphoseg-data">')
    return json.loads(text[start : text.index("</script>", start)])


def open_page(browser, html: Path) -> tuple[Page, list[str], list[str], float]:
    context = browser.new_context(viewport={"width": 1280, "height": 900}, offline=True)
    page = context.new_page()
    errors: list[str] = []
    requests: list[str] = []
    page.on("pageerror", lambda e: errors.append(f"page error: {e}"))
    page.on("console", lambda m: errors.append(f"console: {m.text}") if m.type == "error" else None)
    page.on("request", lambda r: requests.append(r.url))
    started = time.perf_counter()
    page.goto(html.as_uri())
    page.wait_for_function("document.body.dataset.ready !== undefined", timeout=120_000)
    seconds = time.perf_counter() - started
    state = page.evaluate("document.body.dataset.ready")
    if state != "true":
        raise SystemExit(f"{html.name}: the page did not draw: {page.inner_text('body')[:300]}")
    return page, errors, requests, seconds


def check_panel(page: Page, html: Path, data: dict, panel: int) -> str:
    regions = data["panels"][panel]["regions"]
    pixels = page.evaluate(CANVAS_PIXELS, panel)
    background = (244, 244, 242)
    drawn = [p for p in pixels if max(abs(a - b) for a, b in zip(p, background)) > 12]
    share = len(drawn) / len(pixels)
    if share < 0.05:
        raise SystemExit(f"{html.name} panel {panel}: only {share:.1%} of the canvas is drawn")
    # Shading changes lightness, not hue: a region is seen when enough drawn pixels share its hue.
    seen = []
    for region in regions:
        h, s = hue_saturation(hex_rgb(region["colour"]))
        if s < 0.25 or region["area"] < 0.1:
            continue
        near = 0
        for p in drawn:
            ph, ps = hue_saturation(p)
            if ps > 0.15 and min(abs(ph - h), 1 - abs(ph - h)) < 0.03:
                near += 1
        seen.append((region["id"], near / len(drawn)))
    missing = [(r, f) for r, f in seen if f < 0.005]
    if not seen or len(missing) > len(seen) // 2:
        raise SystemExit(f"{html.name} panel {panel}: region colours not on the canvas: {seen}")
    # A real click on the two largest regions shows their ids.
    largest = sorted(regions, key=lambda r: -r["area"])[:2]
    page.locator(f"#panel-{panel} canvas").scroll_into_view_if_needed()
    for region in largest:
        point = page.evaluate("([p, id]) => morphoseg.pointOfRegion(p, id)", [panel, region["id"]])
        if point is None:
            raise SystemExit(f"{html.name} panel {panel}: region {region['id']} is nowhere in view")
        page.mouse.click(point["x"], point["y"])
        info = page.inner_text(f"#info-{panel}")
        if not info.startswith(f"region {region['id']} ·"):
            raise SystemExit(
                f"{html.name} panel {panel}: clicked region {region['id']}, the page says {info!r}"
            )
    return f"{share:.0%} drawn, colours {', '.join(f'{r}: {f:.0%}' for r, f in seen)}"


def check(morphoseg: Path) -> None:
    out = Path(tempfile.mkdtemp())
    figure = ROOT / "testdata/meshes/figure.obj"
    torus = ROOT / "testdata/meshes/wavy_torus.obj"
    run = lambda *a: subprocess.run(
        [str(morphoseg), "-q", *map(str, a)], check=True, stdout=subprocess.DEVNULL
    )
    cube = ROOT / "testdata/meshes/cube_quads.obj"
    run("segment", figure, "--regions", "4", "--seg", out / "figure.seg")
    run("index", "build", figure, torus, cube, "-o", out / "three.idx")
    pages = {
        "labels.html": ["view", figure, "--seg", out / "figure.seg"],
        "two.html": ["view", figure, torus, "--regions", "5"],
        "proxy.html": ["view", figure, "--regions", "4", "--max-faces", "1000"],
        "query.html": ["query", out / "three.idx", figure, "-k", "3", "--html"],
    }
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        for name, command in pages.items():
            html = out / name
            # A query page's name follows --html; query prints its results on stdout.
            if command[0] == "query":
                run(*command, html, "--json")
            else:
                run(*command, "-o", html)
            data = page_data(html)
            page, errors, requests, seconds = open_page(browser, html)
            notes = [check_panel(page, html, data, i) for i in range(len(data["panels"]))]
            outside = [u for u in requests if not u.startswith("file:")]
            if outside or errors:
                raise SystemExit(f"{name}: requests {outside}, errors {errors}")
            print(f"view {name}: ready in {seconds:.2f} s; " + "; ".join(notes))
        browser.close()
    print("view: pages draw offline from a file URL, clicks name the region under the mouse")


def time_page(morphoseg: Path, mesh: Path) -> None:
    out = Path(tempfile.mkdtemp())
    html = out / "page.html"
    started = time.perf_counter()
    subprocess.run([str(morphoseg), "view", str(mesh), "-o", str(html)], check=True)
    written = time.perf_counter() - started
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        for attempt in range(3):
            page, errors, _, seconds = open_page(browser, html)
            print(
                f"{mesh.name}: page {html.stat().st_size / 1e6:.1f} MB written in {written:.2f} s, "
                f"loaded and drawn in {seconds:.2f} s (try {attempt + 1}){' ' + str(errors) if errors else ''}"
            )
            page.context.close()
        browser.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--morphoseg", type=Path, required=True)
    parser.add_argument("--time", type=Path, metavar="MESH")
    args = parser.parse_args()
    if args.time:
        time_page(args.morphoseg.resolve(), args.time)
    else:
        check(args.morphoseg.resolve())


if __name__ == "__main__":
    sys.exit(main())
