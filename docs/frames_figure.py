"""Draw docs/frames.png: the fruit frame {F}, Table I's primitives in it, and a robot base frame.

    .venv/bin/python docs/frames_figure.py          # rewrites docs/frames.png
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.patches import Circle, FancyArrowPatch

from pickseg.plots.style import CHANNEL_COLORS, LABEL_COLORS, new_figure, save

X, Y, Z = CHANNEL_COLORS


def _arrow(ax, a, b, colour, lw=2.5, style="-|>", rad=0.0):
    ax.add_patch(FancyArrowPatch(a, b, arrowstyle=style, mutation_scale=16, color=colour, lw=lw,
                                 connectionstyle=f"arc3,rad={rad}", zorder=5))


def _frame(ax, o, size, names, colours, fs=12, into=True):
    (ox, oy) = o
    _arrow(ax, o, (ox + size, oy), colours[0])
    _arrow(ax, o, (ox, oy + size), colours[2])
    ax.text(ox + size + 0.03, oy - 0.02, names[0], color=colours[0], fontsize=fs, fontweight="bold", va="center")
    ax.text(ox - 0.02, oy + size + 0.05, names[2], color=colours[2], fontsize=fs, fontweight="bold", ha="center")
    # y points into the page (right-handed x right, z up)
    ax.add_patch(Circle(o, 0.035, fill=False, color=colours[1], lw=2, zorder=6))
    ax.plot([ox - 0.025, ox + 0.025], [oy - 0.025, oy + 0.025], color=colours[1], lw=2, zorder=6)
    ax.plot([ox - 0.025, ox + 0.025], [oy + 0.025, oy - 0.025], color=colours[1], lw=2, zorder=6)
    ax.text(ox - 0.05, oy - 0.07, names[1] + (" (into the page)" if into else ""), color=colours[1],
            fontsize=fs - 2, fontweight="bold", ha="right", va="top")


def main() -> Path:
    fig = new_figure(figsize=(11, 5.2))
    left, right = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.15, 1.0], "wspace": 0.05})
    for ax in (left, right):
        ax.set_aspect("equal")
        ax.set_axis_off()

    # (a) {F} and the primitives
    ax = left
    ax.set_xlim(-0.75, 1.05), ax.set_ylim(-0.62, 0.95)
    ax.plot([0, 0], [0.1, 0.9], color="#6b4f2a", lw=9, solid_capstyle="butt", alpha=0.45, zorder=1)
    ax.text(0.04, 0.86, "stem (the stand)", fontsize=9, color="#6b4f2a")
    ax.add_patch(Circle((0, 0), 0.1, color="#f4a259", ec="#9c5a1a", lw=1.5, alpha=0.55, zorder=2))
    _frame(ax, (0, 0), 0.5, ("x", "y", "z"), CHANNEL_COLORS)
    ax.text(-0.14, 0.1, "{F}", fontsize=15, fontweight="bold", ha="right")
    _arrow(ax, (0.2, -0.22), (0.62, -0.22), LABEL_COLORS["pull"], lw=3.5)
    ax.text(0.64, -0.22, "pull: along x", color=LABEL_COLORS["pull"], fontsize=11, fontweight="bold", va="center")
    _arrow(ax, (-0.45, -0.05), (-0.45, 0.35), LABEL_COLORS["slide"], lw=3.5)
    ax.text(-0.5, 0.15, "slide:\nin the y–z\nplane", color=LABEL_COLORS["slide"], fontsize=11,
            fontweight="bold", ha="right", va="center")
    _arrow(ax, (0.62, 0.12), (0.62, -0.08), LABEL_COLORS["twist"], lw=2.5, rad=-1.4)
    ax.text(0.72, 0.03, "twist: about x", color=LABEL_COLORS["twist"], fontsize=11, fontweight="bold", va="center")
    _arrow(ax, (0.16, 0.14), (0.16, -0.14), LABEL_COLORS["tilt"], lw=2.5, rad=0.9)
    ax.text(0.2, 0.27, "tilt: about y\n(x turns towards z)", color=LABEL_COLORS["tilt"], fontsize=10,
            fontweight="bold", va="bottom")
    _arrow(ax, (-0.14, 0.62), (0.14, 0.62), LABEL_COLORS["swing"], lw=2.5, rad=0.5)
    ax.text(-0.16, 0.70, "swing: about z (the stem)", color=LABEL_COLORS["swing"], fontsize=11,
            fontweight="bold", ha="right")
    ax.set_title("(a) {F}: origin at the fruit, z along the stem, x the way a pull goes", fontsize=10, loc="left")
    ax.text(-0.72, -0.55, "Seen from the side. Table I names a primitive by these axes, so velocities\n"
            "must be expressed in {F} (pickseg's default: poses are in {F}).", fontsize=9, color="0.25")

    # (b) a base-frame log
    ax = right
    ax.set_xlim(-0.15, 1.25), ax.set_ylim(-0.62, 0.95)
    _frame(ax, (0.05, -0.35), 0.25, ("x$_B$", "y$_B$", "z$_B$"), CHANNEL_COLORS, fs=10, into=False)
    ax.text(0.05, -0.56, "robot base {B}: where a UR logger writes its poses", fontsize=9)
    fx, fy = 0.95, 0.05
    ax.add_patch(Circle((fx, fy), 0.06, color="#f4a259", ec="#9c5a1a", lw=1.5, alpha=0.55, zorder=2))
    ax.plot([fx, fx], [fy + 0.06, fy + 0.42], color="#6b4f2a", lw=6, alpha=0.45, zorder=1)
    _frame(ax, (fx, fy), 0.18, ("x$_F$", "y$_F$", "z$_F$"), CHANNEL_COLORS, fs=10, into=False)
    ax.annotate("", xy=(fx - 0.04, fy - 0.03), xytext=(0.08, -0.34),
                arrowprops={"arrowstyle": "-|>", "ls": "--", "color": "0.4", "lw": 1.3})
    ax.text(0.32, -0.30, "first pose 0.3–1 m from {B}'s origin:\npickseg warns", fontsize=9, color="0.2")
    ax.text(-0.1, 0.88, "Fix it with --frame:", fontsize=10, fontweight="bold")
    rows = [("px,py,pz,qw,qx,qy,qz", "{F}'s pose in {B}"), ("FILE.json", "the same, as a file"),
            ("initial", "the first tool pose is {F}"), ("", "(the hand starts aligned"), ("", " with the fruit)")]
    ax.text(-0.1, 0.64, "\n".join(f"  {a:<22}{b}" for a, b in rows), fontsize=8.5, family="monospace",
            va="center")
    ax.set_title("(b) a log in the robot's base frame", fontsize=10, loc="left")
    return save(fig, Path(__file__).with_name("frames.png"))


if __name__ == "__main__":
    print(f"wrote {main()}")
