"""The HTML bake report (:func:`build_report`) and the bake-folder reader it shares with the preview."""

from skinbake.report.bake_folder import BakeFolder


def build_report(out_dir, *, render_preview: bool = True):
    """Write ``<out_dir>/report.html``; see :func:`skinbake.report.build.build_report`."""
    from skinbake.report.build import build_report as _build

    return _build(out_dir, render_preview=render_preview)


__all__ = ["BakeFolder", "build_report"]
