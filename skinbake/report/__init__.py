"""The HTML bake report (:func:`build_report`) and the bake-folder reader it shares with the preview."""

from skinbake.report.bake_folder import BakeFolder


def build_report(out_dir, *, render_preview: bool = True, on_note=None):
    """Write ``<out_dir>/report.html``; see :func:`skinbake.report.build.build_report`."""
    from skinbake.report.build import build_report as _build

    return _build(out_dir, render_preview=render_preview, on_note=on_note)


def report_is_current(out_dir) -> bool:
    """Whether the folder's report was built from its current manifest; see
    :func:`skinbake.report.build.is_current`."""
    from skinbake.report.build import is_current

    return is_current(out_dir)


def build_report_if_stale(out_dir, *, render_preview: bool = True, on_note=None) -> bool:
    """Rebuild ``<out_dir>/report.html`` (and ``shaders/``) unless it was built from the manifest now
    there (:func:`report_is_current`: after a bake that changed the manifest, one skipped with
    ``--no-report``, or one killed half-way); returns whether it was rebuilt. A no-op bake rewrites
    nothing."""
    if report_is_current(out_dir):
        return False
    build_report(out_dir, render_preview=render_preview, on_note=on_note)
    return True


__all__ = ["BakeFolder", "build_report", "build_report_if_stale", "report_is_current"]
