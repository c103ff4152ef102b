"""The request schema: built per app from AnimationParams and the app's own Limits instance."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import pytest

from ttvs import pipeline
from ttvs.web import schemas
from ttvs.web.limits import Limits

HELLO = {"text": "你好，世界。", "engine": "silent"}


@dataclass(frozen=True)
class _Extended(pipeline.AnimationParams):
    """AnimationParams as another engineer might extend it."""

    lead_ms: float = 40.0  #: how far the mouth leads the sound, ms
    paper: bool = False  #: reproduce the paper exactly
    #: frames of hold at a bilabial closure
    hold_frames: int = 2


def test_every_animation_field_is_in_the_api(client):
    props = client.get("/openapi.json").json()["components"]["schemas"]["SpeakRequest"]
    props = props["properties"]
    for f in dataclasses.fields(pipeline.AnimationParams):
        if f.name in schemas.SERVER_ONLY:
            continue
        assert f.name in props, f.name
        assert props[f.name]["default"] == f.default, f.name
    d = client.get("/api/v1/info").json()["defaults"]
    for f in dataclasses.fields(pipeline.AnimationParams):
        if f.name not in schemas.SERVER_ONLY:
            assert d[f.name] == f.default, f.name


def test_a_new_animation_field_appears_with_its_type_default_and_doc(make_client, monkeypatch):
    monkeypatch.setattr(pipeline, "AnimationParams", _Extended)
    client = make_client()
    spec = client.get("/openapi.json").json()["components"]["schemas"]
    props = spec["SpeakRequest"]["properties"]
    assert props["lead_ms"]["type"] == "number" and props["lead_ms"]["default"] == 40.0
    assert props["lead_ms"]["description"] == "how far the mouth leads the sound, ms"
    assert props["paper"]["type"] == "boolean" and props["paper"]["default"] is False
    assert props["hold_frames"]["type"] == "integer"
    assert props["hold_frames"]["description"] == "frames of hold at a bilabial closure"
    assert client.get("/api/v1/info").json()["defaults"]["lead_ms"] == 40.0
    # the value reaches the pipeline and is part of the cache key
    # (the real AnimationParams refuses a lead in paper mode: lead 10 and paper, separately)
    a = client.post("/api/v1/speak", json={**HELLO, "lead_ms": 10}).json()
    assert a["params"]["lead_ms"] == 10.0 and a["params"]["paper"] is False
    p = client.post("/api/v1/speak", json={**HELLO, "lead_ms": 0, "paper": True}).json()
    assert p["params"]["paper"] is True and p["id"] != a["id"]
    b = client.post("/api/v1/speak", json=HELLO).json()
    assert b["params"]["lead_ms"] == 40.0 and a["id"] != b["id"]
    # its type is checked (422), and a float is never NaN or infinite
    r = client.post("/api/v1/speak", json={**HELLO, "lead_ms": "soon"})
    assert r.status_code == 422 and "lead_ms" in r.json()["error"]
    r = client.post("/api/v1/speak", json={**HELLO, "lead_ms": 10**400})
    assert r.status_code == 422, r.text[:300]
    r = client.post("/api/v1/speak", json={**HELLO, "hold_frames": 10**400})
    assert r.status_code == 422, r.text[:300]


def test_the_text_cap_is_the_apps_own(make_client):
    client = make_client(max_text_chars=30000, max_stream_chars=30000)
    # 25,000 characters: over the default stream cap (20,000), under this app's
    text = ("你" * 119 + "。") * 208 + "你" * 40
    assert len(text) == 25_000
    r = client.post("/api/v1/speak/stream", json={**HELLO, "text": text})
    assert r.status_code == 200, r.text[:300]
    assert r.text.splitlines()[-1].startswith('{"done":true')
    props = client.get("/openapi.json").json()["components"]["schemas"]["SpeakRequest"]
    assert props["properties"]["text"]["anyOf"][0]["maxLength"] == 30000
    assert "30000 for /speak/stream" in props["properties"]["text"]["description"]
    # and a lower cap is the schema's too: over it, 422 before any work
    low = make_client(max_text_chars=10, max_stream_chars=20)
    r = low.post("/api/v1/speak/stream", json={**HELLO, "text": "你" * 21})
    assert r.status_code == 422 and "20" in r.json()["error"]


@pytest.mark.parametrize("limit", [5, 20_000, 50_000])
def test_models_follow_the_limits_instance(limit):
    m = schemas.build_models(Limits(max_stream_chars=limit))
    m.speak(text="你" * limit)
    with pytest.raises(ValueError, match="at most"):
        m.speak(text="你" * (limit + 1))
    assert m.video(text="你", size=128).key_body() == m.speak(text="你").key_body()


def test_server_paths_are_never_fields():
    fields = schemas.animation_fields()
    assert "profile" not in fields  # the API takes inline profiles instead
    assert set(fields) <= {f.name for f in dataclasses.fields(pipeline.AnimationParams)}
