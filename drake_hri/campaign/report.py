"""The campaign summary: derived columns, per-group statistics, plots and DIR/summary.html.

Derived columns are pandas expressions (``DataFrame.eval``) over a row's metrics and parameters, e.g.
``rms_position_error_m_astc / rms_position_error_m_stc``; a path with dots is written in backticks
(`` `force_H_N.0` ``), and a boolean column's mean is the fraction of rows where it holds. A derived
column that needs a column absent from the results (a metric only some groups produce) is left out with
a note. Statistics and plots use the ``ok`` rows; the failures table lists the others.
"""

from __future__ import annotations

import html
import pathlib
import re
import typing

import numpy as np
import pandas as pd

from drake_hri.campaign.spec import ID_COLUMNS, STATUS_COLUMNS
from drake_hri.campaign.spec import Campaign


def add_derived(campaign: Campaign, results: pd.DataFrame) -> typing.Tuple[pd.DataFrame, typing.List[str]]:
    """``results`` with the campaign's derived columns, and notes on those that could not be evaluated."""
    df = results.copy()
    notes = []
    for name, expression in campaign.derived.items():
        try:
            value = df.eval(expression)
        except (KeyError, pd.errors.UndefinedVariableError) as e:
            notes.append(f"derived {name!r} not evaluated: {e}")
            continue
        df[name] = value.astype(float) if value.dtype == bool else value
    return df, notes


def metric_columns(campaign: Campaign, df: pd.DataFrame) -> typing.List[str]:
    """The summarised columns: the campaign's ``metrics`` (those present), else every numeric metric and
    derived column."""
    fixed = set(ID_COLUMNS) | set(STATUS_COLUMNS) | set(campaign.parameters())
    if campaign.metrics:
        return [m for m in campaign.metrics if m in df.columns]
    return [c for c in df.columns if c not in fixed and pd.api.types.is_numeric_dtype(df[c])]


def group_labels(campaign: Campaign, df: pd.DataFrame) -> pd.Series:
    """One label per row: ``path=value, ...`` of the ``group_by`` paths (``all`` without any)."""
    if not campaign.group_by:
        return pd.Series("all", index=df.index)
    return df[list(campaign.group_by)].astype(str).apply(
        lambda r: ", ".join(f"{p}={v}" for p, v in r.items()), axis=1)


def statistics(campaign: Campaign, df: pd.DataFrame) -> pd.DataFrame:
    """Mean, std, min, max and count per group and metric over the ``ok`` rows."""
    ok = df[df["status"] == "ok"]
    cols = metric_columns(campaign, ok)
    if ok.empty or not cols:
        return pd.DataFrame(columns=["group", "metric", "mean", "std", "min", "max", "n"])
    stats = ok[cols].groupby(group_labels(campaign, ok)).agg(["mean", "std", "min", "max", "count"])
    stats = stats.stack(level=0, future_stack=True).reset_index()
    stats.columns = ["group", "metric", "mean", "std", "min", "max", "n"]
    return stats[stats["n"] > 0].reset_index(drop=True)


def write_summary(campaign: Campaign, results: pd.DataFrame, out_dir) -> pathlib.Path:
    """Writes DIR/summary.html, DIR/summary.csv (the statistics) and one PNG per metric under DIR/plots:
    a box plot per group and the metric against every scalar numeric parameter (grid: mean and spread per
    value; random: every run)."""
    from matplotlib.figure import Figure  # no pyplot: no backend, nothing left open
    out = pathlib.Path(out_dir)
    plots = out / "plots"
    plots.mkdir(parents=True, exist_ok=True)
    df, notes = add_derived(campaign, results)
    stats = statistics(campaign, df)
    stats.to_csv(out / "summary.csv", index=False)
    ok = df[df["status"] == "ok"]
    labels = group_labels(campaign, ok)
    numeric = [p for p in campaign.parameters() if p in ok.columns and pd.api.types.is_numeric_dtype(ok[p])]
    images = []
    for metric in metric_columns(campaign, ok):
        values = ok[metric].astype(float)
        if not np.isfinite(values).any():
            continue
        fig = Figure(figsize=(4.5 * (1 + len(numeric)), 3.6))
        axes = fig.subplots(1, 1 + len(numeric), squeeze=False)
        groups = [g for g in sorted(set(labels)) if np.isfinite(values[labels == g]).any()]
        data = [values[(labels == g) & np.isfinite(values)] for g in groups]
        axes[0, 0].boxplot(data, showmeans=True)
        axes[0, 0].set_xticks(range(1, len(groups) + 1), [_short(g) for g in groups], rotation=20,
                              fontsize="small")
        axes[0, 0].set_ylabel(metric)
        axes[0, 0].set_title(f"{metric} per group", fontsize="small")
        for ax, p in zip(axes[0, 1:], numeric):
            if p in campaign.grid:
                by = ok.groupby(p)[metric].agg(["mean", "std", "min", "max"])
                ax.errorbar(by.index, by["mean"], yerr=by["std"].fillna(0.0), fmt="o-", capsize=3,
                            label="mean +- std")
                ax.fill_between(by.index, by["min"], by["max"], alpha=0.2, label="min..max")
                ax.legend(fontsize="small")
            else:
                ax.plot(ok[p], values, ".", alpha=0.6)
            ax.set_xlabel(p)
            ax.set_ylabel(metric)
        fig.tight_layout()
        name = re.sub(r"[^A-Za-z0-9_.-]", "_", metric) + ".png"
        fig.savefig(plots / name, dpi=90)
        images.append((metric, f"plots/{name}"))
    failures = df[df["status"] != "ok"]
    fail_cols = [c for c in list(ID_COLUMNS) + campaign.parameters() + ["status", "error"] if c in df.columns]
    counts = df["status"].value_counts().to_dict() if not df.empty else {}
    parts = [f"<html><head><meta charset='utf-8'><title>{html.escape(campaign.campaign)}</title></head><body>",
             f"<h1>Campaign {html.escape(campaign.campaign)}</h1>",
             f"<p>{html.escape(campaign.description)}</p>",
             f"<p>Base scenario <code>{html.escape(campaign.scenario)}</code>; {len(df)} rows: "
             + ", ".join(f"{k}: {v}" for k, v in sorted(counts.items())) + "</p>"]
    parts += [f"<p><i>{html.escape(n)}</i></p>" for n in notes]
    parts += ["<h2>Statistics (ok rows)</h2>", stats.to_html(index=False, float_format=lambda v: f"{v:.6g}"),
              "<h2>Failures</h2>",
              failures[fail_cols].to_html(index=False) if len(failures) else "<p>none</p>", "<h2>Plots</h2>"]
    parts += [f"<h3>{html.escape(m)}</h3><img src='{src}'>" for m, src in images]
    parts.append("</body></html>")
    path = out / "summary.html"
    path.write_text("\n".join(parts))
    return path


def _short(label: str, width: int = 40) -> str:
    """The label's end (where the values are) when it is too long for a tick."""
    return label if len(label) <= width else "..." + label[-(width - 3):]
