"""How the discount factor shapes value propagation from a goal (the paper's Figures 2.5a/b, redone exactly).

A deterministic gridworld with walls; reward 1 on arriving at the goal, which ends the episode. Exact value
iteration gives V*(s) = gamma ** (d(s) - 1), d the shortest-path distance to the goal. With a low gamma
(0.5) the value, and the difference between neighbouring cells that a greedy policy has to resolve,
vanishes within a few steps of the goal; with a suitable gamma (0.95) it reaches across the whole grid.

Run:  python bench/gamma_effect.py [--out docs/img] [--gammas 0.5 0.95] [--no-plot]
Prints a markdown table and writes OUT/gamma_effect.png (matplotlib, Agg).
"""

from __future__ import annotations

import argparse
import math
import sys
from collections import deque
from collections.abc import Sequence
from pathlib import Path

import numpy as np

__all__ = ["GRID", "bfs_distance", "main", "value_iteration"]

#: '#' wall, 'G' goal, '.' free.
GRID = (
    "............",
    "............",
    "...######...",
    "........#...",
    "........#.G.",
    "..#######...",
    "............",
    "............",
)
MOVES = ((-1, 0), (1, 0), (0, -1), (0, 1), (0, 0))  # up, down, left, right, stay


def _cells(grid: Sequence[str]) -> tuple[list[tuple[int, int]], tuple[int, int]]:
    free = [(r, c) for r, row in enumerate(grid) for c, ch in enumerate(row) if ch != "#"]
    goal = next((r, c) for r, row in enumerate(grid) for c, ch in enumerate(row) if ch == "G")
    return free, goal


def _step(grid: Sequence[str], r: int, c: int, dr: int, dc: int) -> tuple[int, int]:
    r2, c2 = r + dr, c + dc
    if 0 <= r2 < len(grid) and 0 <= c2 < len(grid[0]) and grid[r2][c2] != "#":
        return r2, c2
    return r, c


def bfs_distance(grid: Sequence[str]) -> np.ndarray:
    """Shortest-path distance (in moves) of every cell to the goal; NaN on walls."""
    _, goal = _cells(grid)
    dist = np.full((len(grid), len(grid[0])), np.nan)
    dist[goal] = 0
    todo = deque([goal])
    while todo:
        r, c = todo.popleft()
        for dr, dc in MOVES[:4]:
            r2, c2 = _step(grid, r, c, dr, dc)
            if np.isnan(dist[r2, c2]):
                dist[r2, c2] = dist[r, c] + 1
                todo.append((r2, c2))
    return dist


def value_iteration(grid: Sequence[str], gamma: float, *, tol: float = 1e-13) -> np.ndarray:
    """Exact V* (value iteration to ``tol``): reward 1 on arriving at the goal (terminal, V = 0 there)."""
    free, goal = _cells(grid)
    V = np.zeros((len(grid), len(grid[0])))
    while True:
        new = V.copy()
        for r, c in free:
            if (r, c) == goal:
                continue
            best = -math.inf
            for dr, dc in MOVES:
                nxt = _step(grid, r, c, dr, dc)
                best = max(best, 1.0 if nxt == goal else gamma * V[nxt])
            new[r, c] = best
        if np.max(np.abs(new - V)) < tol:
            out = new.copy()
            for r, row in enumerate(grid):
                for c, ch in enumerate(row):
                    if ch == "#":
                        out[r, c] = np.nan
            return out
        V = new


def _plot(grid: Sequence[str], gammas: Sequence[float], values: dict[float, np.ndarray],
          dist: np.ndarray, path: Path) -> None:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - matplotlib is a test dependency
        raise SystemExit("matplotlib is needed for the figure: pip install 'ltlrl[plot]' "
                         "(or run with --no-plot)") from exc
    fig, axes = plt.subplots(1, 1 + len(gammas), figsize=(4.2 * (1 + len(gammas)), 3.6),
                             constrained_layout=True)
    ax = axes[0]
    d = np.arange(1, int(np.nanmax(dist)) + 1)
    for g in gammas:
        ax.plot(d, g ** (d - 1), marker="o", ms=3, label=f"γ = {g}")
    ax.axhline(0.01, color="grey", lw=0.8, ls="--")
    ax.text(d[-1], 0.012, "1% of the goal reward", ha="right", va="bottom", fontsize=8, color="grey")
    ax.set_yscale("log")
    ax.set_xlabel("distance to goal (steps)")
    ax.set_ylabel("V*(s)")
    ax.set_title("value against distance")
    ax.legend()
    goal = _cells(grid)[1]
    for ax, g in zip(axes[1:], gammas, strict=True):
        shown = values[g].copy()
        shown[goal] = 1.0  # the goal itself: its reward
        im = ax.imshow(shown, cmap="viridis", vmin=0.0, vmax=1.0)
        ax.plot(goal[1], goal[0], marker="*", color="red", ms=12)
        ax.set_title(f"V*(s), γ = {g}")
        ax.set_xticks([])
        ax.set_yticks([])
    fig.colorbar(im, ax=list(axes[1:]), shrink=0.8)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    tmp.replace(path)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the illustration; print the table; write the figure."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parent.parent / "docs" / "img",
                        help="folder for gamma_effect.png (default: docs/img)")
    parser.add_argument("--gammas", type=float, nargs="+", default=[0.5, 0.95])
    parser.add_argument("--no-plot", action="store_true", help="print the table only")
    args = parser.parse_args(argv)
    bad = [g for g in args.gammas if not 0.0 < g < 1.0]
    if bad:
        parser.error(f"--gammas must be in (0, 1), got {bad[0]}")

    dist = bfs_distance(GRID)
    values = {g: value_iteration(GRID, g) for g in args.gammas}
    for g, v in values.items():  # the exact closed form, as a self-check
        free = ~np.isnan(dist) & (dist > 0)
        if not np.allclose(v[free], g ** (dist[free] - 1), atol=1e-10):
            raise SystemExit(f"value iteration disagrees with gamma**(d-1) for gamma = {g}")

    print(f"Grid {len(GRID)}x{len(GRID[0])} with walls, goal reward 1 (terminal); V*(s) = γ^(d-1).\n")
    print("| distance d | " + " | ".join(f"V*, γ = {g}" for g in args.gammas)
          + " | " + " | ".join(f"V*(d) − V*(d+1), γ = {g}" for g in args.gammas) + " |")
    print("|---:|" + "---:|" * (2 * len(args.gammas)))
    far = int(np.nanmax(dist))
    for d in sorted({d for d in (1, 2, 3, 5, 8, 10, 15, 20) if d < far} | {far}):
        row = [f"{g ** (d - 1):.4g}" for g in args.gammas] + [f"{g ** (d - 1) * (1 - g):.3g}"
                                                                for g in args.gammas]
        print(f"| {d} | " + " | ".join(row) + " |")
    print()
    for g in args.gammas:
        reach = 1 + math.ceil(math.log(0.01) / math.log(g))
        print(f"- γ = {g}: V* falls below 1% of the goal reward from distance {reach} on "
              f"(the farthest cell of this grid is at {int(np.nanmax(dist))}).")
    if not args.no_plot:
        path = args.out / "gamma_effect.png"
        _plot(GRID, args.gammas, values, dist, path)
        print(f"\nFigure: {path}")
    print("\nCommand: python bench/gamma_effect.py " + " ".join(sys.argv[1:] if argv is None else argv))
    return 0


if __name__ == "__main__":
    sys.exit(main())
