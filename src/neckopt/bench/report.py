"""The bench's ``report.html``: best so far against evaluations and rounds, the per-method table."""

from __future__ import annotations

from ..fileio import write_atomic


def write_report(out, study, summary, curves, reference, ref_note, settings):
    import html

    from ..report import embed_png, plots

    pdir = out / "plots"
    pdir.mkdir(parents=True, exist_ok=True)
    label = "hypervolume" if study.spec.multi_objective else None
    imgs = "".join(
        embed_png(plots.best_so_far(curves, x, reference, plots.PlotFile(pdir / f"best_so_far_{x}", ("pdf",)), label))
        for x in ("evaluation", "round")
    )
    ref = "unknown" if reference is None else f"{reference:.6g} ({ref_note})"
    doc = (
        f"<!DOCTYPE html><html><head><meta charset='utf-8'>"
        f"<title>{html.escape(study.spec.name)} — neckopt bench</title>"
        "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto}"
        "table{border-collapse:collapse;font-size:12px}"
        "td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}img{max-width:100%}</style></head><body>"
        f"<h1>{html.escape(study.spec.name)}: benchmark</h1>"
        f"<p>{html.escape(str(settings))}; reference {html.escape(ref)}</p>"
        f"<h2>{'Hypervolume of the front so far' if label else 'Best so far'} (median over seeds, noise-free)</h2>"
        f"{imgs}<h2>Per method</h2>"
        f"{summary.to_html(index=False, float_format=lambda v: f'{v:.4g}', border=0)}</body></html>"
    )
    write_atomic(out / "report.html", doc)
