"""A PNG plot of the main FAP curves with the visemes and syllables on the time axis.

Top panel: FAPs 3 (open_jaw), 4 (lower_t_midlip), 5 (raise_b_midlip), 6 (stretch_l_cornerlip),
16/17 (push_b/t_lip) and 44 (raise_tongue_tip) against time, with a tick at every keyframe.
Bottom panel: the keyframes' viseme ids at their times (upper row) and the pinyin at the syllable
centres (lower row). Dashed guides mark syllable boundaries across both panels.

Matplotlib is used through its object API on an Agg canvas (no display, no pyplot global state).
Long inputs draw only their first :data:`MAX_PLOT_S` seconds (the title says so), which keeps the
plot readable and its cost bounded (well under a second or two).
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

from ttvs import resources, timebase
from ttvs.types import FapTrack, Keyframe, Timeline

from .atomic import atomic_output

#: The curves drawn, by FAP number.
PLOT_FAPS: tuple[int, ...] = (3, 4, 5, 6, 16, 17, 44)
#: Longest stretch of time drawn (s); longer inputs show their beginning.
MAX_PLOT_S = 30.0
#: Default image size in pixels (width, height) and resolution.
SIZE_PX: tuple[int, int] = (1600, 800)
DPI = 100
#: Most curve points drawn per pixel column (denser tracks are subsampled).
_POINTS_PER_PX = 2


def _syllable_spans(timeline: Timeline | None, t_end: float) -> list[tuple[float, float, str]]:
    if timeline is None:
        return []
    spans = []
    for i, s in enumerate(timeline.syllables):
        start, end = timeline.syllable_span(i)
        if start < t_end:
            spans.append((start, min(end, t_end), s.pinyin))
    return spans


def write_plot(
    path: str | os.PathLike[str],
    track: FapTrack,
    keyframes: Sequence[Keyframe] = (),
    timeline: Timeline | None = None,
    *,
    size_px: tuple[int, int] = SIZE_PX,
) -> None:
    """Write the FAP-curve plot as PNG (atomically).

    Parameters
    ----------
    path : str or PathLike
        Output ``.png``.
    track : FapTrack
        The track; ``values`` shape ``(n_frames, 68)`` in FAP units.
    keyframes : sequence of Keyframe, optional
        Labelled on the time axis at their times.
    timeline : Timeline, optional
        Pinyin at syllable centres and guides at syllable boundaries.
    size_px : (int, int)
        Image width and height in pixels.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    width_px, height_px = size_px
    # The timeline may run a fraction of a frame past the last frame.
    duration_s = max(track.duration_s, timeline.duration_s if timeline is not None else 0.0)
    t_end = min(duration_s, MAX_PLOT_S)
    capped = duration_s > MAX_PLOT_S
    n_show = min(track.n_frames, timebase.seconds_to_frame(t_end, track.fps) + 1)
    stride = max(1, int(np.ceil(n_show / (width_px * _POINTS_PER_PX))))
    frames = np.arange(0, n_show, stride)
    times = timebase.frame_times(track.n_frames, track.fps)[frames]
    values = np.asarray(track.values)[frames]

    mask = np.asarray(track.mask, dtype=bool)
    faps = [f for f in PLOT_FAPS if mask[f - 1]] or list(PLOT_FAPS)
    names = {info.fap: info.name for info in resources.fap_table()}

    fig = Figure(figsize=(width_px / DPI, height_px / DPI), dpi=DPI)
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(2, 1, height_ratios=(4.0, 0.8), hspace=0.05)
    ax = fig.add_subplot(grid[0])
    lab = fig.add_subplot(grid[1], sharex=ax)
    fig.subplots_adjust(left=0.06, right=0.99, top=0.93, bottom=0.07)

    for f in faps:
        ax.plot(times, values[:, f - 1], linewidth=1.3, label=f"{f} {names.get(f, '')}")
    x_end = max(t_end, 1.0 / track.fps)
    pad = 0.012 * x_end  # room for the labels of keyframes at 0 and at the end
    ax.set_xlim(-pad, x_end + pad)
    ax.axhline(0.0, color="0.6", linewidth=0.6)
    ax.set_ylabel("FAP units")
    ax.legend(loc="upper right", fontsize=8, ncol=len(faps), framealpha=0.85)
    ax.grid(True, axis="y", alpha=0.3)
    ax.tick_params(labelbottom=False)
    title = f"{track.name}: FAP curves, {track.fps:g} fps, {duration_s:.2f} s"
    if capped:
        title += f" (first {MAX_PLOT_S:g} s shown)"
    ax.set_title(title, fontsize=11)

    kfs = sorted((k for k in keyframes if k.t_s <= t_end), key=lambda k: k.t_s)
    kf_t = np.array([k.t_s for k in kfs], dtype=np.float64)
    if kfs:
        ax.plot(kf_t, np.zeros_like(kf_t), "|", color="k", markersize=8, label="_keyframes")

    spans = _syllable_spans(timeline, t_end)
    bounds = sorted({b for s, e, _ in spans for b in (s, e) if 0.0 < b < x_end})
    for a in (ax, lab):
        if bounds:
            a.vlines(
                bounds,
                0,
                1,
                transform=a.get_xaxis_transform(),
                colors="0.55",
                linestyles="dashed",
                linewidth=0.7,
            )

    lab.set_ylim(0.0, 1.0)
    lab.set_yticks([])
    lab.set_xlabel("time (s)")
    for k in kfs:
        lab.text(
            k.t_s,
            0.97,
            k.viseme,
            rotation=90,
            ha="center",
            va="top",
            fontsize=8,
            color="0.15" if k.part != "rest" else "0.5",
            clip_on=True,
        )
    if spans:
        # Horizontal pinyin when syllables are wide enough on screen, else vertical.
        px_per_s = width_px * 0.93 / (x_end + 2 * pad)
        narrow = min(e - s for s, e, _ in spans) * px_per_s < 45
        for s, e, py in spans:
            lab.text(
                0.5 * (s + e),
                0.03,
                py,
                rotation=90 if narrow else 0,
                ha="center",
                va="bottom",
                fontsize=8,
                color="tab:blue",
                clip_on=True,
            )

    with atomic_output(path, suffix=".png") as tmp:
        fig.savefig(str(tmp), format="png", dpi=DPI)
