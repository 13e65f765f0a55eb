"""The README's screenshot:

    xvfb-run -s '-screen 0 1920x1080x24' .venv/bin/como-studio --script docs/make_screenshot.py --size 1600x900

Opens the default sample, selects the last two seconds of the left-arm rows, asks for an edit,
shows the end of the clip with the source's ghost, and saves docs/studio.png.
"""

from pathlib import Path


def run(studio, driver):
    yield from driver.wait_ready()
    ui = studio.ui
    ui.playing = False
    yield from driver.click(*_center(ui.rects["instruction"]))
    yield from driver.type("raise the left hand at the end")
    yield from driver.key("enter")
    yield from driver.wait_ready()
    ui.frame = 150.0
    yield from driver.frames(3)
    yield from driver.screenshot(Path(__file__).with_name("studio.png"))


def _center(rect):
    return (rect[0] + rect[2]) / 2, (rect[1] + rect[3]) / 2
