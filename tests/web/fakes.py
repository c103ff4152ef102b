"""Small stand-ins for stage entry points that are not there yet (tests of ``ttvs.web`` only).

:func:`install_missing` sets an attribute on a stage package only when the real one is missing,
so once a stage lands its real code is used and these fakes are never touched. Each fake keeps
the real contract (types, errors, shapes) with trivial content: one syllable per hanzi, 0.25 s
each, a sine tone as audio, a synthetic face whose mouth opens with FAP 3/5.
"""

from __future__ import annotations

import re
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np

from ttvs.errors import FaceError, InputError
from ttvs.registry import Registry
from ttvs.types import (
    N_FAPS,
    VISEME_COLUMNS,
    VISEME_FAPS,
    Break,
    Face,
    FapTrack,
    Keyframe,
    Phone,
    Speech,
    SpeechOptions,
    Syllable,
    Timeline,
)

INSTALLED: list[str] = []

_HAN = re.compile(r"[\u4e00-\u9fff]")
_PINYIN = re.compile(r"^([bpmfdtnlgkhjqxrzcsyw]h?)?([a-zv]+?)([1-5])?$")
_INITIALS = ("zh", "ch", "sh", "b", "p", "m", "f", "d", "t", "n", "l", "g", "k", "h", "j", "q",
             "x", "r", "z", "c", "s")


# -- text ---------------------------------------------------------------------------------------


def analyze(text_in: str) -> tuple[Syllable, ...]:
    if not _HAN.search(text_in or ""):
        raise InputError(f"no Chinese characters in {text_in[:20]!r}")
    out: list[Syllable] = []
    finals = ("a", "i", "u", "ao", "e", "ou")
    for ch in text_in:
        if _HAN.match(ch):
            f = finals[ord(ch) % len(finals)]
            out.append(Syllable(ch, f"b{f}1", "b", f, 1))
        elif ch in "，,、；;" and out:
            out[-1] = Syllable(*[getattr(out[-1], a) for a in ("text", "pinyin", "initial",
                                                               "final", "tone")], Break.PHRASE)
        elif ch in "。！？!?.\n" and out:
            out[-1] = Syllable(*[getattr(out[-1], a) for a in ("text", "pinyin", "initial",
                                                               "final", "tone")], Break.SENTENCE)
    return tuple(out)


def parse_pinyin(src: str) -> tuple[Syllable, ...]:
    out = []
    for tok in re.findall(r"[a-zv]+[1-5]?", src.lower()):
        ini = next((i for i in _INITIALS if tok.startswith(i)), "")
        rest = tok[len(ini):].rstrip("12345") or "a"
        tone = int(tok[-1]) if tok[-1].isdigit() else 5
        out.append(Syllable(tok, tok if tok[-1].isdigit() else tok + "5", ini, rest, tone))
    if not out:
        raise InputError(f"no pinyin syllables in {src[:20]!r}")
    return tuple(out)


# -- speech -------------------------------------------------------------------------------------


class _FakeEngine:
    sample_rate: int | None = None
    name = "fake"

    def synthesize(self, sylls: Sequence[Syllable], options: SpeechOptions) -> Speech:
        k = 1.0 / options.rate
        t = 0.0
        phones = [Phone("pause", "sil", 0.0, 0.1 * k)]
        t = 0.1 * k
        for i, s in enumerate(sylls):
            if s.initial:
                phones.append(Phone("initial", s.initial, t, t + 0.07 * k, i))
                t += 0.07 * k
            phones.append(Phone("final", s.final, t, t + 0.18 * k, i))
            t += 0.18 * k
            if s.break_after >= Break.PHRASE:
                phones.append(Phone("pause", "sil", t, t + 0.2 * k))
                t += 0.2 * k
        phones.append(Phone("pause", "sil", t, t + 0.1 * k))
        t += 0.1 * k
        tl = Timeline(tuple(sylls), tuple(phones), t, self.name)
        if self.sample_rate is None:
            return Speech(tl)
        n = int(round(t * self.sample_rate))
        audio = (0.2 * np.sin(2 * np.pi * 220 * np.arange(n) / self.sample_rate)).astype(np.float32)
        return Speech(tl, audio, self.sample_rate)


class _Silent(_FakeEngine):
    name = "silent"


class _Voiced(_FakeEngine):
    name = "fastspeech2"
    sample_rate = 24000


class _Espeak(_FakeEngine):
    name = "espeak"
    sample_rate = 22050


ENGINES: Registry[type] = Registry("speech engine")
ENGINES.add("fastspeech2", _Voiced)
ENGINES.add("espeak", _Espeak)
ENGINES.add("silent", _Silent)


def synthesize(sylls, *, engine: str, options: SpeechOptions) -> Speech:
    return ENGINES.get(engine)().synthesize(sylls, options)


# -- visemes, FAPs ------------------------------------------------------------------------------

_F_A = np.array([510, -100, -690, -30, -30, -90, -90, -620, -620, -160, -160, 0, -30, 0,
                 -400, -100, -300, 0, -100, -510, -45, -45, -40, -40, -520, -520, -260, -260],
                dtype=np.float64)
VISEME_IDS = ("I_bpm", "I_f", "I_dtn", "I_l", "I_gkh", "I_jqx", "I_zhchshr", "I_zcs", "I_dtn_u",
              "I_l_u", "I_gkh_u", "I_jqx_u", "I_zhchshr_u", "I_zcs_u", "F_a", "F_ai", "F_ao",
              "F_o", "F_ou", "F_e", "F_ei", "F_er", "F_i", "F_u", "F_v", "REST")


def load_visemes(profile: str | None = None) -> dict[str, np.ndarray]:
    table = {v: _F_A * (i % 7) / 6.0 for i, v in enumerate(VISEME_IDS)}
    table["F_a"] = _F_A.copy()
    table["REST"] = np.zeros(28)
    table["I_bpm"] = np.zeros(28)
    if profile is not None:
        import tomllib

        from ttvs.errors import DataFileError

        data = tomllib.loads(Path(profile).read_text(encoding="utf-8"))
        for vid, over in data.items():
            if vid not in table:
                raise DataFileError(profile, f"unknown viseme {vid!r}")
            for fap_no, val in over.items():
                table[vid][VISEME_FAPS.index(int(fap_no))] = float(val)
    return table


def keyframes(tl: Timeline, table) -> tuple[Keyframe, ...]:
    out = []
    for p in tl.phones:
        mid = (p.start_s + p.end_s) / 2
        if p.kind == "pause":
            out.append(Keyframe(mid, "REST", "rest", None, table["REST"]))
        elif p.kind == "initial":
            out.append(Keyframe(mid, "I_bpm", "initial", p.syllable, table["I_bpm"]))
        else:
            vid = {"a": "F_a", "i": "F_i", "u": "F_u", "ao": "F_ao", "e": "F_e", "ou": "F_ou"}.get(
                p.label, "F_a")
            out.append(Keyframe(mid, vid, "final", p.syllable, table[vid]))
    return tuple(out)


def coarticulate(kfs, alpha: float):
    return tuple(kfs)


INTERPOLATORS: Registry[object] = Registry("interpolation")
for _n in ("quadratic", "hermite", "linear"):
    INTERPOLATORS.add(_n, _n)


def interpolate(kfs, duration_s, fps, *, kind, beta0, beta0_if, beta0_fi) -> FapTrack:
    from ttvs import timebase

    n = timebase.n_frames(duration_s, fps)
    t = timebase.frame_times(n, fps)
    kt = np.array([k.t_s for k in kfs])
    kv = np.stack([k.faps for k in kfs])
    values = np.zeros((n, N_FAPS))
    for j, col in enumerate(VISEME_COLUMNS):
        values[:, col] = np.interp(t, kt, kv[:, j])
    mask = np.zeros(N_FAPS, bool)
    mask[VISEME_COLUMNS] = True
    return FapTrack(fps=float(fps), values=values, mask=mask)


def add_blinks(track: FapTrack, seed: int = 0) -> FapTrack:
    values = track.values.copy()
    mask = track.mask.copy()
    mask[18:22] = True
    k = min(len(values) - 1, int(track.fps * 0.5))
    values[k, 18:20] = 1000.0
    return FapTrack(track.fps, values, mask, track.name)


# -- face ---------------------------------------------------------------------------------------

_FACE_SIZE = 256


def _synthetic_face() -> Face:
    s = _FACE_SIZE
    yy, xx = np.mgrid[0:s, 0:s]
    img = np.zeros((s, s, 3), np.uint8)
    img[:] = (60, 70, 90)
    head = ((xx - s / 2) / (s * 0.36)) ** 2 + ((yy - s / 2) / (s * 0.46)) ** 2 <= 1
    img[head] = (225, 185, 160)
    for ex in (0.38, 0.62):
        eye = ((xx - ex * s) / 12) ** 2 + ((yy - 0.42 * s) / 6) ** 2 <= 1
        img[eye] = (40, 30, 30)
    lips = (((xx - s / 2) / 34) ** 2 + ((yy - 0.72 * s) / 9) ** 2 <= 1)
    img[lips] = (180, 60, 70)
    # vertices: a coarse grid + the lip feature points
    cx, my = s / 2, 0.72 * s
    pts = {"2.2": (cx, my - 0.5), "2.3": (cx, my + 0.5), "2.4": (cx + 30, my),
           "2.5": (cx - 30, my), "2.6": (cx + 15, my - 0.5), "2.7": (cx - 15, my - 0.5),
           "2.8": (cx + 15, my + 0.5), "2.9": (cx - 15, my + 0.5), "8.1": (cx, my - 9),
           "8.2": (cx, my + 9), "8.3": (cx + 36, my), "8.4": (cx - 36, my),
           "2.1": (cx, 0.92 * s), "9.15": (cx, 0.6 * s)}
    grid = [(x, y) for y in np.linspace(0.5 * s, s - 1, 6) for x in np.linspace(0, s - 1, 7)]
    verts = np.array(list(pts.values()) + grid, dtype=np.float64)
    from scipy.spatial import Delaunay

    tri = Delaunay(verts).simplices.astype(np.int32)
    fp = {k: i for i, k in enumerate(pts)}
    return Face(image=img, vertices=verts, triangles=tri, regions=np.zeros(len(verts), np.int8),
                feature_points=fp, fapu={"MNS0": 0.12 * s, "MW0": 60.0, "ENS0": 50.0,
                                         "ES0": 60.0, "IRISD0": 12.0},
                landmarks={}, crop=(0, 0, s), name="fake")


def load_face(spec=None) -> Face:
    if spec is None:
        return _synthetic_face()
    p = Path(spec)
    if p.suffix == ".json":
        if not p.exists():
            raise FaceError(f"{p}: no such face")
        return _synthetic_face()
    raise FaceError(f"{p}: no face found")


def fit(photo, points=None) -> Face:
    return load_face(None)


def save_face(face: Face, output) -> None:
    Path(output).write_text("{}", encoding="utf-8")


class _Deformer:
    def __init__(self, face: Face) -> None:
        self.face = face
        fp = face.feature_points
        mns = face.fapu["MNS0"] / 1024
        rows, cols, vals = [], [], []
        lower = ["2.3", "2.8", "2.9", "8.2", "2.1"]
        for lab in lower:  # FAP 3 open_jaw (down), FAP 5 raise_b_midlip (up)
            v = fp[lab]
            rows += [2 * v + 1, 2 * v + 1]
            cols += [2, 4]
            vals += [mns, -mns]
        for lab in ("2.2", "2.6", "2.7"):  # FAP 4 lower_t_midlip (down)
            v = fp[lab]
            rows.append(2 * v + 1)
            cols.append(3)
            vals.append(mns)
        n = len(face.vertices)
        self.m = np.zeros((2 * n, N_FAPS))
        self.m[rows, cols] = vals
        self.rows, self.cols, self.vals = rows, cols, vals

    def __call__(self, values: np.ndarray) -> np.ndarray:
        return self.face.vertices + (self.m @ values).reshape(-1, 2)

    def to_dict(self) -> dict:
        f = self.face
        return {
            "vertices": f.vertices.round(3).tolist(),
            "triangles": f.triangles.tolist(),
            "regions": f.regions.tolist(),
            "matrix": {"shape": [2 * len(f.vertices), N_FAPS], "rows": self.rows,
                       "cols": self.cols, "vals": self.vals},
        }


def deformer(face: Face) -> _Deformer:
    return _Deformer(face)


class Renderer:
    def __init__(self, face: Face, size: int = 512, crop=None) -> None:
        self.face, self.size = face, size

    def frame(self, verts: np.ndarray, values: np.ndarray) -> np.ndarray:
        import cv2

        img = cv2.resize(self.face.image, (self.size, self.size))
        sc = self.size / self.face.image.shape[1]
        fp = self.face.feature_points
        top, bot = verts[fp["2.2"]] * sc, verts[fp["2.3"]] * sc
        if bot[1] - top[1] > 1:
            cv2.rectangle(img, (int(top[0] - 20 * sc), int(top[1])),
                          (int(bot[0] + 20 * sc), int(bot[1])), (30, 10, 10), -1)
        return img


# -- export (video only) ------------------------------------------------------------------------


def write_video(path, frames: Iterator[np.ndarray], *, fps, n_frames, audio=None,
                sample_rate=None, progress=False) -> None:
    n = sum(1 for _ in frames)
    ext = Path(path).suffix.lower()
    head = b"\x1aE\xdf\xa3" if ext == ".webm" else b"\x00\x00\x00\x18ftypisom"
    Path(path).write_bytes(head + f"fake video {n} frames at {fps}".encode())


def check_video_path(path) -> None:
    return None


# -- install ------------------------------------------------------------------------------------

_PLAN = {
    "text": {"analyze": analyze, "parse_pinyin": parse_pinyin},
    "speech": {"ENGINES": ENGINES, "DEFAULT_ENGINE": "fastspeech2", "synthesize": synthesize},
    "viseme": {"load_visemes": load_visemes, "keyframes": keyframes},
    "fap": {"INTERPOLATORS": INTERPOLATORS, "coarticulate": coarticulate,
            "interpolate": interpolate, "add_blinks": add_blinks},
    "face": {"load_face": load_face, "deformer": deformer, "fit": fit, "save_face": save_face},
    "render": {"Renderer": Renderer},
    "export": {"write_video": write_video, "check_video_path": check_video_path},
}


def install_missing() -> list[str]:
    """Fill every missing stage entry with its fake; returns the names filled."""
    import importlib

    for pkg, attrs in _PLAN.items():
        mod = importlib.import_module(f"ttvs.{pkg}")
        for name, obj in attrs.items():
            if not hasattr(mod, name):
                setattr(mod, name, obj)
                INSTALLED.append(f"{pkg}.{name}")
    return INSTALLED
