"""The red lips' edge in a decoded MP4 keeps its hue (issue 8 item 4: no green fringe).

4:2:0 video stores one chroma sample per 2 x 2 pixels: a lip pixel beside the teeth or the dark
cavity shares its chroma with them and decodes greyer and greener. The writer converts RGB to
YUV itself (BT.709, sharp-YUV chroma and luma, tagged) and quantizes chroma finer. Measured here
on the default face's F_a at 512 px: the shift toward green, ``G - (R + B) / 2`` decoded minus
rendered, over the pixels within 2 px of the inner lip contour, decoding the way a browser does
(the stream's matrix, bilinear chroma upsampling), against the writer's old path (PyAV's own
rgb24 -> yuv420p, BT.601, untagged, decoded as BT.601).
"""

from __future__ import annotations

from fractions import Fraction

import cv2
import numpy as np
import pytest

av = pytest.importorskip("av")

from ttvs.export import write_video  # noqa: E402
from ttvs.types import VISEME_COLUMNS  # noqa: E402

MATRICES = {"bt709": (0.2126, 0.0722), "bt601": (0.299, 0.114)}


def _decode(path, matrix):
    """Decoded RGB frames (float, 0..255): limited range, bilinear chroma, the given matrix."""
    kr, kb = MATRICES[matrix]
    kg = 1.0 - kr - kb
    out = []
    with av.open(str(path)) as c:
        for fr in c.decode(video=0):
            a = fr.to_ndarray()  # planar yuv420p: (H * 3 / 2, W)
            h, w = fr.height, fr.width
            y = (a[:h].astype(np.float32) - 16) * 255 / 219
            uv = a[h:].reshape(-1)
            n = (h // 2) * (w // 2)

            def up(p, h=h, w=w):
                p = p.reshape(h // 2, w // 2).astype(np.float32)
                return (cv2.resize(p, (w, h), interpolation=cv2.INTER_LINEAR) - 128) * 255 / 224

            cb, cr = up(uv[:n]), up(uv[n:])
            r = y + 2 * (1 - kr) * cr
            b = y + 2 * (1 - kb) * cb
            g = (y - kr * r - kb * b) / kg
            out.append(np.clip(np.stack([r, g, b], -1), 0, 255))
    return out


def _old_path(path, frames, fps=25):
    """The writer before: rgb24 frames handed to libx264 (swscale converts), CRF 20."""
    with av.open(str(path), "w") as c:
        s = c.add_stream("libx264", rate=fps)
        s.width, s.height = frames[0].shape[1], frames[0].shape[0]
        s.pix_fmt = "yuv420p"
        s.options = {"crf": "20", "preset": "veryfast"}
        for k, a in enumerate(frames):
            vf = av.VideoFrame.from_ndarray(a, format="rgb24")
            vf.pts, vf.time_base = k, Fraction(1, fps)
            for p in s.encode(vf):
                c.mux(p)
        for p in s.encode(None):
            c.mux(p)


@pytest.fixture(scope="module")
def lips_frame(default_face_and_deformer_or_skip):
    from ttvs.render import Renderer
    from ttvs.viseme import load_visemes

    face, deform = default_face_and_deformer_or_skip
    r = Renderer(face, size=512)
    f = np.zeros(68)
    f[VISEME_COLUMNS] = load_visemes()["F_a"]
    img = r.frame(deform(f), f)
    v = r.to_output(deform(f))
    poly = np.concatenate([v[r.mouth.lips.upper], v[r.mouth.lips.lower][::-1]])
    line = np.zeros(img.shape[:2], np.uint8)
    cv2.polylines(line, [np.round(poly).astype(np.int32)], True, 1, 1)
    band = cv2.dilate(line, np.ones((5, 5), np.uint8)) > 0  # within 2 px of the contour
    return img, band


@pytest.fixture(scope="module")
def default_face_and_deformer_or_skip():
    try:
        from ttvs import face as face_mod

        f = face_mod.load_face()
        return f, face_mod.deformer(f)
    except (ImportError, AttributeError) as e:  # pragma: no cover
        pytest.skip(f"no default face: {e}")


def _greener(src, dec, band):
    s = src.astype(np.float32)
    g_src = s[..., 1] - 0.5 * (s[..., 0] + s[..., 2])
    g_dec = dec[..., 1] - 0.5 * (dec[..., 0] + dec[..., 2])
    return (g_dec - g_src)[band]


def test_lip_edge_keeps_its_hue_in_the_decoded_mp4(tmp_path, lips_frame):
    img, band = lips_frame
    frames = [img] * 6
    new = write_video(tmp_path / "new.mp4", frames, fps=25, progress=False)
    _old_path(tmp_path / "old.mp4", frames)
    d_new = _greener(img, _decode(new, "bt709")[3], band)
    d_old = _greener(img, _decode(tmp_path / "old.mp4", "bt601")[3], band)
    p99_new, p99_old = np.percentile(d_new, 99), np.percentile(d_old, 99)
    # measured: 7.7 (new) against 13.2 (old) levels; without the sharp-YUV refinement 11.0
    assert p99_new < 9.0, p99_new
    assert p99_new < 0.7 * p99_old, (p99_new, p99_old)
    assert np.abs(d_new).mean() < np.abs(d_old).mean()


def test_mp4_is_browser_playable_and_tagged(tmp_path, lips_frame):
    """yuv420p High profile (every browser; High 4:4:4 is not), BT.709 limited range tagged so
    players decode with the matrix the frames were encoded with."""
    img, _ = lips_frame
    out = write_video(tmp_path / "a.mp4", [img] * 3, fps=25, progress=False)
    with av.open(str(out)) as c:
        cc = c.streams.video[0].codec_context
        assert cc.pix_fmt == "yuv420p"
        assert cc.profile == "High"
        assert (cc.colorspace, cc.color_range, cc.color_primaries, cc.color_trc) == (1, 1, 1, 1)


def test_the_conversion_is_exact_on_flat_colours():
    from ttvs.export.video import rgb_to_yuv420p

    rgb = np.zeros((8, 8, 3), np.uint8)
    rgb[:] = (200, 90, 80)
    yuv = rgb_to_yuv420p(rgb)
    kr, kb = MATRICES["bt709"]
    y = kr * 200 + (1 - kr - kb) * 90 + kb * 80
    assert abs(int(yuv[0, 0]) - round(16 + y * 219 / 255)) <= 1
    cb = (80 - y) / (2 * (1 - kb))
    cr = (200 - y) / (2 * (1 - kr))
    assert abs(int(yuv[8, 0]) - round(128 + cb * 224 / 255)) <= 1
    assert abs(int(yuv[10, 0]) - round(128 + cr * 224 / 255)) <= 1


def _reference_yuv420p(rgb, iterations=3):
    """The conversion written out at full resolution (the writer's first version): each sharp
    step upsamples the chroma bilinearly to full size and takes the 2 x 2 means back."""
    kr, kb = MATRICES["bt709"]
    kg = 1.0 - kr - kb
    x = rgb.astype(np.float64)
    h, w = x.shape[:2]

    def box(c):
        return c.reshape(h // 2, 2, w // 2, 2).mean(axis=(1, 3))

    def up(c):
        return cv2.resize(c.astype(np.float32), (w, h), interpolation=cv2.INTER_LINEAR)

    cb_box = box((x[..., 2] - (kr * x[..., 0] + kg * x[..., 1] + kb * x[..., 2])) / (2 * (1 - kb)))
    cr_box = box((x[..., 0] - (kr * x[..., 0] + kg * x[..., 1] + kb * x[..., 2])) / (2 * (1 - kr)))
    cb, cr = cb_box, cr_box
    for _ in range(iterations):
        cb = cb + (cb_box - box(up(cb)))
        cr = cr + (cr_box - box(up(cr)))
    k_b = (2 * (1 - kb) - 2 * kb * (1 - kb) / kg) / 3
    k_r = (2 * (1 - kr) - 2 * kr * (1 - kr) / kg) / 3
    luma = x.mean(axis=2) - k_b * up(cb) - k_r * up(cr)
    y = np.floor(np.clip(luma * 219 / 255 + 16.5, 0, 255))
    u = np.floor(np.clip(cb * 224 / 255 + 128.5, 0, 255))
    v = np.floor(np.clip(cr * 224 / 255 + 128.5, 0, 255))
    return np.concatenate([y.ravel(), u.ravel(), v.ravel()]).reshape(h * 3 // 2, w)


@pytest.mark.parametrize("iterations", [0, 3])
def test_the_fast_conversion_matches_the_full_resolution_reference(lips_frame, iterations):
    """The half-resolution refinement (one 3 x 3 filter per step) is the full-resolution one:
    on the lips frame and on noise (every edge sharp), at most one level apart (rounding)."""
    from ttvs.export.video import rgb_to_yuv420p

    img, _ = lips_frame
    noise = np.random.default_rng(3).integers(0, 256, (64, 96, 3), dtype=np.uint8)
    for rgb in (img, noise):
        ref = _reference_yuv420p(rgb, iterations)
        if iterations == 0:  # plain BT.709 luma, not the mean of R, G and B
            kr, kb = MATRICES["bt709"]
            y = rgb.astype(np.float64) @ np.array([kr, 1 - kr - kb, kb])
            ref[: rgb.shape[0]] = np.floor(y * 219 / 255 + 16.5)
        diff = np.abs(rgb_to_yuv420p(rgb, iterations=iterations).astype(int) - ref)
        assert diff.max() <= 1, diff.max()
        assert (diff > 0).mean() < 1e-3
