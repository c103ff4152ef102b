"""Design the template mesh on one photo's landmarks: recipes, regions, contours, FDP labels.

Run once by ``scripts/make_default_face.py`` on the default photo; the result is stored in
``ttvs/data/faces/default/mesh.json`` and re-evaluated on other photos by :mod:`ttvs.face.fit`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ttvs.face.mesh import (
    LIP_FDP_T,
    REGIONS,
    align_lid_columns,
    block_polygons,
    close_slit,
    evaluate_recipes,
    point_segment_distance,
    polygon_contains,
    template,
)


class _Builder:
    def __init__(self, landmarks: np.ndarray) -> None:
        self.lm = landmarks
        self.recipes: list[dict[str, Any]] = []
        self.regions: list[int] = []
        self.fp: dict[str, int] = {}
        self.contours: dict[str, list[int]] = {}
        self.by_mp: dict[int, int] = {}

    def add(self, recipe: dict[str, Any], region: str) -> int:
        self.recipes.append(recipe)
        self.regions.append(REGIONS[region])
        return len(self.recipes) - 1

    def mp(self, i: int, region: str) -> int:
        i = int(i)
        if i not in self.by_mp:
            self.by_mp[i] = self.add({"k": "mp", "i": i}, region)
        return self.by_mp[i]


def design(landmarks: np.ndarray, image_size: tuple[int, int]) -> dict[str, Any]:
    """Build the template on landmarks (478, 2) of a ``(width, height)`` photo.

    Returns
    -------
    dict
        ``recipes`` (list), ``regions`` (list of int), ``feature_points`` (label -> vertex),
        ``contours`` (name -> vertex list), ``oval`` (vertex list of the face outline).
    """
    tpl = template()
    lm = np.asarray(landmarks, dtype=np.float64)[:, :2]
    b = _Builder(lm)

    # Lip block: rings inner, mid, outer, skin; each corner_r, upper 11, corner_l, lower 11.
    lips = tpl["lips"]
    n = 2 * lips["half_segments"]
    ts = [k / n for k in range(n + 1)]
    ring_idx: dict[str, dict[str, list[int]]] = {}
    for ring in ("inner", "outer", "mid", "skin"):  # mid needs inner and outer
        up: list[int] = []
        lo: list[int] = []
        for side, chain in (("upper", up), ("lower", lo)):
            for k, t in enumerate(ts):
                if side == "lower" and k in (0, n):
                    chain.append(up[k])  # corners shared by both contours
                    continue
                if ring in ("outer", "mid") and k in (0, n):
                    # One corner vertex for the inner, mid and outer contour (2.4 = 8.3, 2.5 = 8.4,
                    # as in Xface models): they are a few pixels apart and must move together.
                    chain.append(ring_idx["inner"][side][k])
                    continue
                region = "lip_corner" if k in (0, n) else f"{side}_lip"
                if ring in ("inner", "outer"):
                    rec = {"k": "curve", "c": f"{ring}_{side}", "t": t}
                elif ring == "mid":
                    rec = {
                        "k": "blend",
                        "a": ring_idx["inner"][side][k],
                        "b": ring_idx["outer"][side][k],
                        "w": 0.5,
                    }
                else:
                    outer = ring_idx["outer"]
                    sy = (
                        lips["skin_scale_y_upper"]
                        if side == "upper"
                        else lips["skin_scale_y_lower"]
                    )
                    oy = lips["skin_offset_upper"] if side == "upper" else lips["skin_offset_lower"]
                    rec = {
                        "k": "scaled",
                        "of": outer[side][k],
                        "center": [outer["upper"][0], outer["upper"][n]],
                        "sx": lips["skin_scale_x"],
                        "sy": sy,
                    }
                    if k not in (0, n):
                        rec["oy"] = oy
                chain.append(b.add(rec, region))
        ring_idx[ring] = {"upper": up, "lower": lo}
        b.contours[f"lip_{ring}_upper"] = up
        b.contours[f"lip_{ring}_lower"] = lo
    for t, labels in LIP_FDP_T.items():
        k = int(round(t * n))
        iu, il, ou, ol = labels
        b.fp[iu] = ring_idx["inner"]["upper"][k]
        b.fp[il] = ring_idx["inner"]["lower"][k]
        b.fp[ou] = ring_idx["outer"]["upper"][k]
        b.fp[ol] = ring_idx["outer"]["lower"][k]

    # Eyes: lid contours, pupil, skin rings.
    eyes = tpl["eyes"]
    for side in ("r", "l"):
        up_mp = eyes[f"{side}_upper"]
        n_lid = len(up_mp) - 1
        corner_o, corner_i = b.mp(up_mp[0], "eye"), b.mp(up_mp[-1], "eye")
        for lid in ("upper", "lower"):
            inner = [
                b.add({"k": "lid", "eye": side, "lid": lid, "f": k / n_lid}, "eye")
                for k in range(1, n_lid)
            ]
            b.contours[f"eye_{side}_{lid}"] = [corner_o, *inner, corner_i]
        b.contours[f"eye_{side}_pupil"] = [b.mp(eyes[f"{side}_pupil"], "eye")]
        b.contours[f"eye_{side}_above"] = [b.mp(i, "eye") for i in eyes[f"{side}_above"]]
        b.contours[f"eye_{side}_below"] = [b.mp(i, "eye") for i in eyes[f"{side}_below"]]
    for side in ("r", "l"):
        b.contours[f"brow_{side}"] = [b.mp(i, "eyebrow") for i in tpl["brows"][side]]
    for i in tpl["nose"]["points"]:
        b.mp(i, "static")

    # Face outline: the stretch from jaw angle to jaw angle through the chin moves with the jaw.
    oval_mp = tpl["outline"]["oval"]
    j0, j1 = oval_mp.index(tpl["fdp"]["2.13"]), oval_mp.index(tpl["fdp"]["2.14"])
    oval = [b.mp(i, "jaw" if j0 <= k <= j1 else "static") for k, i in enumerate(oval_mp)]
    b.contours["face_oval"] = oval

    # Geometry for region rules (landmark-based, this photo).
    mouth_c = 0.5 * (lm[lips["inner_upper"][0]] + lm[lips["inner_upper"][-1]])
    mw = lm[lips["outer_upper"][-1], 0] - lm[lips["outer_upper"][0], 0]
    nose_y = lm[tpl["fdp"]["9.15"], 1]
    mns = mouth_c[1] - nose_y
    pupils = lm[[eyes["r_pupil"], eyes["l_pupil"]]]
    es = pupils[1, 0] - pupils[0, 0]
    eye_y = pupils[:, 1].mean()
    ens = nose_y - eye_y
    oval_poly = lm[oval_mp]

    def classify(p: np.ndarray) -> str:
        dx = abs(p[0] - mouth_c[0])
        if not polygon_contains(oval_poly, p[None])[0]:
            return "static"
        if p[1] > mouth_c[1] + 0.15 * mns:
            return "jaw"
        if p[1] > nose_y + 0.15 * mns:
            return "upper_lip" if dx < 0.42 * mw else "cheek"
        if p[1] > eye_y + 0.3 * ens and dx > 0.3 * es:
            return "cheek"
        return "static"

    # Lid centres: the middle lid column (not a landmark).
    for side, (top, bottom) in (("l", ("3.1", "3.3")), ("r", ("3.2", "3.4"))):
        mid = len(b.contours[f"eye_{side}_upper"]) // 2
        b.fp[top] = b.contours[f"eye_{side}_upper"][mid]
        b.fp[bottom] = b.contours[f"eye_{side}_lower"][mid]
    for label, i in tpl["fdp"].items():
        if label in b.fp:
            continue
        if int(i) not in b.by_mp:
            b.mp(i, classify(lm[i]))
    for label, i in tpl["fdp"].items():
        if label not in b.fp:
            b.fp[label] = b.by_mp[int(i)]

    # Fill: farthest-point sampling over the remaining landmarks.
    verts, _ = evaluate_recipes(b.recipes, lm, image_size, oval)
    fill = tpl["fill"]
    lip_mp = {
        int(i)
        for name in ("inner_upper", "inner_lower", "outer_upper", "outer_lower")
        for i in lips[name]
    }
    cand = np.array([i for i in range(468) if i not in b.by_mp and i not in lip_mp])
    cp = lm[cand]
    ok = polygon_contains(oval_poly, cp) & (point_segment_distance(cp, oval_poly) > 0.05 * es)
    polys = block_polygons(b.contours)
    eye_rings = [
        verts[b.contours[f"eye_{s}_above"] + b.contours[f"eye_{s}_below"][::-1]] for s in ("r", "l")
    ]
    for poly in [verts[polys[0]], *eye_rings]:
        ok &= ~polygon_contains(poly, cp)
        ok &= point_segment_distance(cp, poly) > fill["clearance"] * mw
    cand, cp = cand[ok], cp[ok]
    lower = cp[:, 1] > nose_y - 0.2 * ens
    radius = np.where(lower, fill["spacing_lower"], fill["spacing_upper"]) * es
    d = np.sqrt(((cp[:, None, :] - verts[None, :, :]) ** 2).sum(-1)).min(axis=1)
    chosen = []
    while True:
        score = d / radius
        j = int(np.argmax(score))
        if score[j] < 1.0:
            break
        chosen.append(int(cand[j]))
        d = np.minimum(d, np.hypot(*(cp - cp[j]).T))
    for i in chosen:
        b.mp(i, classify(lm[i]))

    # Margin: rings around the face outline, then the crop box border.
    m = tpl["margin"]
    for scale, every, clip in zip(m["ring_scales"], m["ring_every"], (0.05, 0.02), strict=True):
        for k in range(0, len(oval), every):
            src = oval[k]
            region = (
                "jaw"
                if (b.regions[src] == REGIONS["jaw"] and scale == m["ring_scales"][0])
                else "static"
            )
            b.add(
                {"k": "scaled", "of": src, "center": oval, "sx": scale, "sy": scale, "clip": clip},
                region,
            )
    segs = m["box_segments"]
    for k in range(4 * segs):
        side, f = divmod(k, segs)
        f /= segs
        u, v = [(f, 0.0), (1.0, f), (1.0 - f, 1.0), (0.0, 1.0 - f)][side]
        b.add({"k": "box", "u": u, "v": v}, "static")

    # The eyeball's upper edge: a twin of each upper-lid vertex (same place at rest), appended
    # last so that every other vertex keeps its number. The eye opening is triangulated on these
    # fixed twins, the lid skin above on the lid vertices that a blink moves: the lid slides down
    # over a still eyeball instead of squashing it (see ttvs.face.mesh.triangulate).
    for side in ("r", "l"):
        up = b.contours[f"eye_{side}_upper"]
        n_lid = len(up) - 1
        twins = [
            b.add({"k": "lid", "eye": side, "lid": "upper", "f": k / n_lid}, "eye")
            for k in range(1, n_lid)
        ]
        b.contours[f"eye_{side}_ball_upper"] = [up[0], *twins, up[-1]]
        # The lash row: above each upper-lid vertex, part of the way up to the crease ring (placed
        # by ttvs.face.mesh.align_lid_columns); the strip between it and the lid (the lashes) moves
        # with the lid as one piece, the skin above it stretches in a blink.
        lash = [
            b.add({"k": "lid", "eye": side, "lid": "upper", "f": k / n_lid}, "eye")
            for k in range(1, n_lid)
        ]
        b.contours[f"eye_{side}_lash"] = lash

    return {
        "recipes": b.recipes,
        "regions": b.regions,
        "feature_points": dict(
            sorted(b.fp.items(), key=lambda kv: [int(x) for x in kv[0].split(".")])
        ),
        "contours": b.contours,
        "oval": oval,
    }


def realize(
    design_: dict[str, Any], landmarks: np.ndarray, image_size: tuple[int, int]
) -> tuple[np.ndarray, tuple[int, int, int]]:
    """Vertex positions and crop of a design on landmarks (slit closed at rest)."""
    lm = np.asarray(landmarks, dtype=np.float64)[:, :2]
    verts, crop = evaluate_recipes(design_["recipes"], lm, image_size, design_["oval"])
    lips = template()["lips"]
    mouth_mns = (
        0.5 * (lm[lips["inner_upper"][0], 1] + lm[lips["inner_upper"][-1], 1])
        - lm[int(template()["fdp"]["9.15"]), 1]
    )
    close_slit(verts, design_["contours"], tol_px=0.03 * mouth_mns)
    align_lid_columns(verts, design_["contours"])
    return verts, crop
