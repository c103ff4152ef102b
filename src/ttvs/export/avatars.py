"""The avatar and animator formats, one registry line each (ARKit, OVR, Rhubarb, Azure)."""

from __future__ import annotations

from . import Exporter, register
from .arkit import write_arkit
from .azure import write_azure
from .ovr import write_ovr
from .rhubarb import write_rhubarb

CSV = "text/csv; charset=utf-8"
JSON = "application/json"

# fmt: off
register(Exporter("arkit", (".csv",), write_arkit, "track", "arkit", "OUT.csv",
                  "ARKit blendshapes, Live Link Face CSV", ("arkit.csv",), CSV, "ARKit CSV"))
register(Exporter("ovr", (".csv",), write_ovr, "keyframes", "ovr", "OUT.csv",
                  "OVR LipSync viseme weights per frame (CSV)", ("ovr.csv",), CSV, "OVR CSV",
                  needs=("keyframes",)))
register(Exporter("rhubarb", (".json", ".tsv"), write_rhubarb, "keyframes", "rhubarb",
                  "OUT.json|OUT.tsv", "Rhubarb Lip Sync mouth cues (JSON or TSV)",
                  ("rhubarb.json", "rhubarb.tsv"), JSON, "Rhubarb", needs=("keyframes",),
                  strict_suffix=True))
register(Exporter("azure", (".json",), write_azure, "timeline", "azure", "OUT.json",
                  "Azure Speech viseme events (JSON)", ("azure.json",), JSON, "Azure",
                  needs=("phones",)))
# fmt: on
