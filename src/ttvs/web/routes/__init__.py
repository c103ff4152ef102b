"""The endpoints, one module per group; each ``router(svc, models)`` returns an APIRouter.

The route modules do not use ``from __future__ import annotations``: FastAPI reads the request
models from the annotations, and the models are built per app (they carry its limits).
"""

from ttvs.web.schemas import ErrorBody

#: The error answers documented on every endpoint that computes.
ERRORS = {c: {"model": ErrorBody} for c in (400, 413, 415, 422, 503, 504)}
