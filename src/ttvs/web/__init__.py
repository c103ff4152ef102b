"""The HTTP API and web page of ttvs: a FastAPI app on :mod:`ttvs.pipeline`.

The server has no speech or animation logic of its own: it validates requests, calls the
pipeline, caches results and enforces limits. ``ttvs serve`` runs :func:`serve`; tests and other
ASGI servers use :func:`create_app`. The API is documented at ``/docs``, an offline reader of the
framework's OpenAPI schema (``/openapi.json``; FastAPI's Swagger UI is at ``/swagger`` but loads
its script from a CDN), the page is at ``/``.

Endpoints
---------
- ``POST /api/v1/speak``: text or pinyin + animation parameters -> the timeline JSON of
  ``ttvs fap`` plus ``audio_url``, ``video_url``, ``fap_url``, ``textgrid_url``, ``json_url``,
  ``track`` (per-frame FAP values, base64 float32) and ``display`` (syllables, phones and
  keyframes with times, for the page).
- ``POST /api/v1/speak/stream``: the same body, longer texts: NDJSON, one line per sentence chunk
  (timeline piece, base64 WAV, FAP frames, time offset), then a ``{"done": true}`` line.
- ``POST /api/v1/video``: the same body (+ ``format``, ``size``) -> MP4 or WebM bytes.
- ``GET /api/v1/visemes``: the 26 viseme vectors (28 FAPs each).
- ``GET /api/v1/face``, ``GET /api/v1/face/photo``: mesh, deformation matrix, feature points of
  the default (or an uploaded) face, and its photo as JPEG.
- ``POST /api/v1/faces``: a photo upload (multipart field ``photo``) -> a fitted face id; needs
  the ``[fit]`` extra (mediapipe), else 501.
- ``GET /api/v1/results/{id}.{wav,fap,json,TextGrid,mp4,webm}``: result files under generated
  ids (a regex checks them; no client-supplied path ever reaches the file system). Ids are
  HMAC-SHA256 of the request under a per-server secret (:mod:`ttvs.web.ids`): stable for the
  cache, not computable offline.
- ``GET /api/v1/info``: engines, interpolators, defaults and the limits below.

Limits (defaults; every one is a keyword of :func:`create_app`)
--------------------------------------------------------------
- ``max_text_chars`` = 2000: characters of ``text``/``pinyin`` per ``/speak`` or ``/video``
  request (422 above); ``max_stream_chars`` = 20000 for ``/speak/stream``.
- ``max_json_bytes`` = 256 KiB: a JSON request body (413 above); ``max_profile_chars`` = 64 KiB.
- ``max_upload_bytes`` = 10 MiB: a photo upload (413 above, checked on Content-Length and while
  reading); ``max_upload_pixels`` = 40 MP, read from the image header before anything decodes it
  (image bombs: 413); photos over ``max_face_pixels`` = 16 MP are scaled down before fitting
  (videos are at most 1024 px); content types: JSON endpoints need ``application/json``, the upload
  ``multipart/form-data`` with a JPEG or PNG file (415 otherwise, also when the bytes are not one).
- ``max_jobs`` = 2 pipeline jobs at once (the machine's cores), ``max_queue`` = 16 more waiting
  for a slot; beyond that 503 with ``Retry-After``. Identical requests in flight are computed
  once.
- ``timeout_s`` = 60 s per request (``video_timeout_s`` = 120 s for video): 504 after it (the
  job finishes in the background and is cached; its slot stays taken until then). 2,000
  characters take about 23 s with fastspeech2 here (412 s of speech), 3 s with silent.
- ``max_video_s`` = 60 s of speech for a video (422 above).
- ``memory_bytes`` = 256 MiB of memory for cached results, uploaded faces and face documents
  together (measured sizes, least recently used first; ``cache_entries`` = 4096 entries at
  most), ``cache_bytes`` = 256 MiB of result files in a temporary folder (oldest deleted
  first), ``max_faces`` = 16 uploaded faces on disk.
- ``body_timeout_s`` = 30 s for a request body to arrive (408 after it); ``serve`` also closes
  connections whose request head takes over 10 s (:mod:`ttvs.web.timeouts`).
- ``fps`` 1-60, ``rate`` 0.5-2, ``size`` 64-1024 (even), ``beta0*`` in (0, 1), ``alpha`` in
  [0, 0.5): schema constraints (422).

- engines: every registered one except ``aligned`` (it reads the user's files by path): 422.

Errors are always JSON ``{"error": "one line"}`` (validation errors add ``"details"``):
malformed JSON 400, unknown route or result 404, wrong method 405, body too large 413, wrong
content type 415, usage/input/profile/face errors 422 (an unknown engine, non-Chinese text, a
photo without a face), fitting without the extra 501, engine errors and a full queue 503, time
limit 504, anything unexpected 500 (logged, no traceback to the client); a stream that fails
after it started ends with a JSON error line. The server keeps serving after each of them
(tested). Every response carries the security headers of :mod:`ttvs.web.security`.

Modules
-------
``app`` (:func:`create_app`, :func:`serve`), ``limits`` (:class:`~ttvs.web.limits.Limits`, fixed
names), ``schemas`` (request models), ``errors`` (JSON errors and their handlers), ``middleware``
(content types, body sizes), ``jobs`` (job slots and queue), ``cache`` (memory and file caches),
``ids`` (keyed result ids, file names), ``security`` (headers, allowed hosts), ``timeouts``
(slow clients), ``service`` (what the endpoints do), ``results`` (the payload:
track, display), ``stream`` (sentence chunks, NDJSON), ``profiles`` (inline profiles), ``uploads``
(photo checks), ``routes/`` (the endpoints, one module per group). ``server`` re-exports the
names of the former single module.
"""

from ttvs.web.app import create_app, serve

__all__ = ["create_app", "serve"]
