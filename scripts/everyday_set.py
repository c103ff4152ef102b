"""Build the candidate rows of the everyday polyphone test set from the HSK 3.0 sentences.

Usage: ``python scripts/everyday_set.py SENTENCES_JSON LEAD_GOLD_TSV OUT_TSV [--sample 300]``

``SENTENCES_JSON`` is ``hsk_sentences_audio/data/sentences.json`` of PyPI ``hsk-sentences-audio``
1.0.0 (dataset CC BY-SA 4.0; its own pinyin is context-free and is not used). Two strata of
positions of polyphonic characters (several CC-CEDICT readings for the g2pM model; 一 and 不,
read by their tone sandhi, left out):

- ``disagree``: the rows of ``LEAD_GOLD_TSV`` (hand-labelled by the lead): every position where
  ttvs (main before the everyday changes) and context-free pypinyin (``lazy_pinyin``) gave
  different syllables or full tones;
- ``sample``: ``--sample`` positions drawn at random (seed 0) from all other polyphonic
  positions, with the reading both agree on as the proposed gold.

The rows are written for hand-checking (the gold column is then edited against 现代汉语词典); a
sentence whose index in the JSON is 4 mod 5 is ``held`` (kept out of error analysis), else
``dev``. Run with the ttvs of main before the everyday changes to reproduce the strata.
"""

from __future__ import annotations

import argparse
import json
import random
from pathlib import Path


def norm(p: str) -> str:
    p = p.replace("ü", "v")
    return p if p[-1:].isdigit() else p + "5"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sentences", type=Path)
    ap.add_argument("lead", type=Path)
    ap.add_argument("out", type=Path)
    ap.add_argument("--sample", type=int, default=300)
    args = ap.parse_args()
    from ttvs.text import bilstm, per_char_pinyin

    data = json.loads(args.sentences.read_text(encoding="utf-8"))
    lead = {}
    for line in args.lead.read_text(encoding="utf-8").splitlines():
        if line.startswith("#") or not line.strip():
            continue
        sid, i, ch, gold, sent = line.split("\t")
        lead[(sid, int(i))] = gold
    m = bilstm.model()
    rows, pool = [], []
    for n, s in enumerate(data):
        text = s["chinese"]
        hz = [k for k, c in enumerate(text) if "\u4e00" <= c <= "\u9fff"]
        tokens = per_char_pinyin(text)
        nonspace = [k for k, c in enumerate(text) if not c.isspace()]
        split = "held" if n % 5 == 4 else "dev"
        for hi, pos in enumerate(hz):
            ch = text[pos]
            key = (s["id"], hi)
            if key in lead:  # the lead's rows all count (谁 shéi/shuí too)
                rows.append((s["id"], hi, ch, lead[key], split, "disagree", text))
            elif ch not in "一不" and m.readings(ch):
                ours = norm(tokens[nonspace.index(pos)])
                pool.append((s["id"], hi, ch, ours, split, "sample", text))
    rows += sorted(random.Random(0).sample(pool, args.sample))
    with args.out.open("w", encoding="utf-8") as f:
        f.write("# id\tindex\tchar\tgold\tsplit\tstratum\tsentence\n")
        for r in rows:
            f.write("\t".join(map(str, r)) + "\n")
    print(f"{len(rows)} rows ({len(pool)} polyphonic positions outside the lead's set)")


if __name__ == "__main__":
    main()
