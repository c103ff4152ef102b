"""A turning head leaves no seam where the resampled part of the frame ends."""

from __future__ import annotations

import numpy as np

from ttvs import face as face_mod
from ttvs.kernel.headpose import HEAD_COLUMNS
from ttvs.render import Renderer
from ttvs.types import N_FAPS

AU_PER_DEG = np.pi / 180.0 * 1e5


def test_no_seam_below_the_chin_at_small_angles():
    """At small angles the turning part of the frame ends just below the chin, while the chin's
    FAP-deformed triangles reach further down: clipped at that edge (as before), they left a
    3-4 px step across neck and hair (found in bench_render's own motion, frame 38)."""
    face = face_mod.load_face()
    deform = face_mod.deformer(face)
    r = Renderer(face, size=512, head=face_mod.head_rig(face))
    f = np.zeros(N_FAPS)
    f[2], f[3], f[4] = 350.0, -80.0, -150.0  # the jaw half open
    f[HEAD_COLUMNS] = np.array([-1.76, 1.18, -0.13]) * AU_PER_DEG
    img = r.frame(deform(f), f).astype(np.float64)
    _, (x0, y0, x1, y1) = r._head.field(f[HEAD_COLUMNS])
    assert y1 < 512  # the case: the turning part ends inside the frame
    # mean step between successive rows over the neck, at the edge against the rows around it
    step = np.abs(np.diff(img[:, 130:330], axis=0)).mean(axis=(1, 2))
    around = np.median(step[y1 - 11 : y1 + 10])
    # measured: 3.4 x the surrounding steps before the fix, 1.5 after
    assert step[y1 - 1] < 2.0 * around, (step[y1 - 1], around)
