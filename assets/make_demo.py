"""Make the studio's built-in demo pair (run: python assets/make_demo.py).

A procedural figure (head with a nose, two arms, two legs) mirror-symmetric
in x and in nothing else, and
the same figure re-posed by a near-isometric forward bend, with identical
vertex order (so the ground truth is the identity), plus demo landmarks.
"""

from pathlib import Path

import numpy as np

from icskm_core.io import atomic_write_text
from icskm_core.mesh import write_off
from icskm_core.shapes import bend, icosphere

HERE = Path(__file__).resolve().parent


def figure(subdivisions: int = 4) -> tuple[np.ndarray, np.ndarray]:
    V, F = icosphere(subdivisions)
    x, y, z = V.T
    def lobe(cx, cz, width, height):  # radial bulge centred at a direction
        d2 = (x - cx) ** 2 + (z - cz) ** 2
        return height * np.exp(-d2 / width)
    r = (1.0 + lobe(0.0, 1.0, 0.08, 0.5)                             # head
         + lobe(0.85, 0.35, 0.05, 0.9) + lobe(-0.85, 0.35, 0.05, 0.9)  # arms
         + lobe(0.45, -0.85, 0.05, 1.0) + lobe(-0.45, -0.85, 0.05, 1.0)  # legs
         + 0.35 * np.exp(-(x ** 2 + (y - 0.55) ** 2 + (z - 0.8) ** 2) / 0.03))  # a nose: front and back differ
    V = V * r[:, None] * np.array([1.0, 0.45, 1.3])
    return V, F


def main() -> None:
    V, F = figure()
    V2 = bend(V, 0.9, axis=2, up=1)
    write_off(HERE / "demo_source.off", V, F)
    write_off(HERE / "demo_target.off", V2, F)
    picks = {"head": int(np.argmax(V[:, 2])), "right hand": int(np.argmax(V[:, 0])), "left hand": int(np.argmin(V[:, 0])),
             "right foot": int(np.argmax(V[:, 0] - 3 * V[:, 2])), "left foot": int(np.argmax(-V[:, 0] - 3 * V[:, 2]))}
    lines = ["# demo landmarks: source vertex, target vertex, name (identical vertex order)"]
    lines += [f"{i} {i} {name}" for name, i in picks.items()]
    atomic_write_text(HERE / "demo_landmarks.txt", "\n".join(lines) + "\n")
    print(f"wrote demo pair: {len(V)} vertices, {len(F)} faces")


if __name__ == "__main__":
    main()
