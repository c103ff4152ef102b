"""The g2pM polyphone classifier, re-run in batched numpy.

g2pM 0.1.2.5 (kakaobrain, Apache-2.0) ships a one-layer bidirectional LSTM (64-d character
embeddings, 32 hidden units per direction, two fully connected layers over 876 pronunciation
classes) as numpy pickles. Its own ``G2pM.__call__`` runs one sentence at a time and takes the
arg-max over all 876 classes. Here the same weights run over a padded batch of sentences and the
arg-max is restricted to the readings the character actually has (CC-CEDICT, the model's own
``digest_cedict.pkl``), which avoids impossible answers and gives a probability per reading.
"""

from __future__ import annotations

import importlib.util
import logging
import pickle
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

from ttvs.errors import EngineError

log = logging.getLogger(__name__)

_BOS, _EOS, _UNK = "시", "끝", "<UNK>"  # g2pM's own sentence-boundary / unknown tokens


def _sigmoid(x: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + np.tanh(0.5 * x))  # overflow-free logistic


@dataclass(frozen=True)
class _Direction:
    w_ih: np.ndarray  # (128, 64)
    w_hh: np.ndarray  # (128, 32)
    b: np.ndarray  # (128,)

    def run(self, x: np.ndarray, mask: np.ndarray) -> np.ndarray:
        """Hidden states over time.

        Parameters
        ----------
        x : ndarray, float32, shape (B, T, 64)
            Embedded inputs, already in the direction of travel.
        mask : ndarray, bool, shape (B, T)
            True for real positions; padded steps keep the state unchanged.

        Returns
        -------
        ndarray, float32, shape (B, T, 32)
        """
        n_b, n_t, _ = x.shape
        n_h = self.w_hh.shape[1]
        gates_x = x @ self.w_ih.T + self.b  # (B, T, 128), all input projections at once
        h = np.zeros((n_b, n_h), np.float32)
        c = np.zeros((n_b, n_h), np.float32)
        out = np.empty((n_b, n_t, n_h), np.float32)
        w_hh_t = self.w_hh.T
        for t in range(n_t):
            g = gates_x[:, t] + h @ w_hh_t
            # PyTorch gate order: input, forget, cell, output
            i = _sigmoid(g[:, :n_h])
            f = _sigmoid(g[:, n_h : 2 * n_h])
            cc = np.tanh(g[:, 2 * n_h : 3 * n_h])
            o = _sigmoid(g[:, 3 * n_h :])
            c_new = f * c + i * cc
            h_new = o * np.tanh(c_new)
            m = mask[:, t, None]
            c = np.where(m, c_new, c)
            h = np.where(m, h_new, h)
            out[:, t] = h
        return out


class PolyphoneModel:
    """g2pM's BiLSTM with readings restricted to each character's dictionary readings.

    Use :func:`model` for the cached instance.
    """

    def __init__(self, folder: Path) -> None:
        def load(name: str):
            with open(folder / name, "rb") as fh:
                return pickle.load(fh)  # the package's own model files

        sd = load("np_ckpt.pkl")
        self.char2idx: dict[str, int] = load("char2idx.pkl")
        class2idx: dict[str, int] = load("class2idx.pkl")
        cedict: dict[str, list[str]] = load("digest_cedict.pkl")
        self.classes = [""] * len(class2idx)
        for pron, idx in class2idx.items():
            self.classes[idx] = pron.replace("u:", "v")
        self.emb = sd["embedding.weight"].astype(np.float32)
        self.fw = _Direction(
            sd["lstm.weight_ih_l0"], sd["lstm.weight_hh_l0"],
            sd["lstm.bias_ih_l0"] + sd["lstm.bias_hh_l0"],
        )  # fmt: skip
        self.bw = _Direction(
            sd["lstm.weight_ih_l0_reverse"], sd["lstm.weight_hh_l0_reverse"],
            sd["lstm.bias_ih_l0_reverse"] + sd["lstm.bias_hh_l0_reverse"],
        )  # fmt: skip
        self.w0, self.b0 = sd["logit_layer.0.weight"], sd["logit_layer.0.bias"]
        self.w1, self.b1 = sd["logit_layer.2.weight"], sd["logit_layer.2.bias"]
        #: monophonic character -> its one CC-CEDICT reading (``"lu:4"`` style, as stored)
        self.single: dict[str, str] = {ch: p[0] for ch, p in cedict.items() if len(p) == 1}
        #: polyphonic character -> class indices of its readings
        self.candidates: dict[str, np.ndarray] = {}
        for ch, prons in cedict.items():
            idx = [class2idx[p] for p in prons if p in class2idx]
            if len(prons) > 1 and len(idx) > 1:
                self.candidates[ch] = np.array(idx, dtype=np.intp)

    def readings(self, char: str) -> list[str]:
        """The candidate readings (``"xing2"``, ü as ``v``) of a polyphonic ``char``, or []."""
        idx = self.candidates.get(char)
        return [] if idx is None else [self.classes[i] for i in idx]

    def predict(
        self, sentences: list[str], targets: list[list[int]]
    ) -> list[list[dict[str, float]]]:
        """Reading probabilities of the target characters of a batch of sentences.

        Parameters
        ----------
        sentences : list of str
            B sentences (any length; they are padded to the longest).
        targets : list of list of int
            For each sentence, the positions of its characters to classify; each must be a key of
            :attr:`candidates`.

        Returns
        -------
        list of list of dict
            For each sentence and target, ``{reading: probability}`` over the character's readings.
        """
        if not sentences:
            return []
        unk = self.char2idx[_UNK]
        lengths = np.array([len(s) + 2 for s in sentences])
        n_b, n_t = len(sentences), int(lengths.max())
        ids = np.zeros((n_b, n_t), np.intp)
        rev = np.zeros((n_b, n_t), np.intp)
        for b, s in enumerate(sentences):
            row = [self.char2idx[_BOS]] + [self.char2idx.get(ch, unk) for ch in s]
            row.append(self.char2idx[_EOS])
            ids[b, : len(row)] = row
            rev[b, : len(row)] = row[::-1]
        mask = np.arange(n_t)[None, :] < lengths[:, None]
        h_fw = self.fw.run(self.emb[ids], mask)
        h_bw = self.bw.run(self.emb[rev], mask)
        rows, cols = [], []
        for b, tg in enumerate(targets):
            rows += [b] * len(tg)
            cols += [t + 1 for t in tg]  # +1 for BOS
        rows_a, cols_a = np.array(rows, np.intp), np.array(cols, np.intp)
        # the backward state of position t sits at index length-1-t of the reversed run
        hid = np.concatenate([h_fw[rows_a, cols_a], h_bw[rows_a, lengths[rows_a] - 1 - cols_a]], 1)
        z = np.maximum(hid @ self.w0.T + self.b0, 0.0) @ self.w1.T + self.b1  # (K, 876)
        out: list[list[dict[str, float]]] = []
        k = 0
        for b, tg in enumerate(targets):
            res = []
            for t in tg:
                cand = self.candidates[sentences[b][t]]
                logit = z[k, cand]
                p = np.exp(logit - logit.max())
                p /= p.sum()
                res.append({self.classes[c]: float(q) for c, q in zip(cand, p, strict=False)})
                k += 1
            out.append(res)
        return out


@cache
def model() -> PolyphoneModel:
    """The g2pM model, loaded once (about 0.1 s) from the installed ``g2pM`` package's files."""
    spec = importlib.util.find_spec("g2pM")
    if spec is None or not spec.submodule_search_locations:
        raise EngineError("the g2pM package is not installed: pip install g2pM")
    folder = Path(next(iter(spec.submodule_search_locations)))
    log.debug("loading g2pM weights from %s", folder)
    return PolyphoneModel(folder)
