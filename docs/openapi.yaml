openapi: 3.1.0
# The contract of Tessera's REST API, checked by tests/contract (Schemathesis
# against a real server) and served by the server at GET /api/v1/openapi.json
# (converted to JSON at build time). docs/api.md is the prose version.
info:
  title: Tessera render service
  version: 1.0.0
  summary: Upload glTF scenes and light probes, submit path-tracing jobs, watch them converge.
  description: |
    Every path is absolute (the API's base is `/api/v1`). Errors are a 4xx or
    5xx status with `{"error": {"code", "message"}}`; `code` is one of
    `bad_request` (400), `unauthorized` (401), `forbidden` (403: the
    token's scope is too small), `cross_origin` (403: a `POST` or `DELETE`
    whose `Origin` is not the server's), `host_not_allowed` (403: a `Host`
    that is not a loopback name, an IP address or a `--public-host`),
    `not_found` (404), `method_not_allowed` (405, with an `Allow` header),
    `timeout` (408), `in_use` (409), `too_large` (413),
    `unsupported_media_type` (415), `range_not_satisfiable` (416),
    `invalid` (422), `too_many_jobs` (429), `headers_too_large` (431),
    `internal` (500), `unavailable` (503, with `Retry-After` where waiting
    helps), `storage` (507: the data disk refused the write; nothing was
    kept, send it again once there is room) and `quota` (507: past
    `--max-storage-gb`).

    With `--token-file`, every `/api/` call and `/metrics` needs a token of
    the file as `Authorization: Bearer TOKEN`, or the page's session cookie
    (`POST /api/v1/session`); a token never travels in a URL. Each token has
    a scope, `view`, `submit` or `admin` (docs/security.md): too small a
    scope is a 403 `forbidden`. The limits (`--max-upload-mb`,
    `--max-size`, `--max-spp`, the HTTP layer's) are the server's options:
    beyond them a request gets 408, 413, 422, 429, 431, 503 or 507.
  license:
    name: see the repository
servers:
  - url: http://127.0.0.1:8080
    description: the default of `tessera-server` and `make demo`
security:
  - bearer: []
  - session: []
tags:
  - name: assets
    description: scenes and probes, stored by content id
  - name: jobs
    description: render jobs, their images and their event streams
  - name: farm
    description: the workers
  - name: service
    description: liveness, metrics, this document and the page

paths:
  /api/v1/openapi.json:
    get:
      tags: [service]
      operationId: getOpenApi
      summary: This document, as JSON.
      responses:
        "200":
          description: the OpenAPI 3.1 document
          content:
            application/json:
              schema: {type: object, required: [openapi, paths]}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "408": {$ref: "#/components/responses/Timeout"}
        "431": {$ref: "#/components/responses/HeadersTooLarge"}
        "503": {$ref: "#/components/responses/Unavailable"}

  /api/v1/session:
    post:
      tags: [service]
      operationId: openSession
      summary: Open the page's session with a token (`Authorization`); the answer sets its cookie.
      description: |
        With a token file, the request's bearer token (401 without a good
        one) opens a session: the answer sets `tessera_session`, an
        `HttpOnly; SameSite=Strict` cookie of 256 random bits, valid 12
        hours and kept in the server's memory (a restart ends it), which
        then stands for the token and its scope. Without a token file the
        answer is the same, with no cookie.
      security: [{bearer: []}, {}]
      responses:
        "200":
          description: the session's scope
          headers:
            Set-Cookie:
              description: "`tessera_session=...; HttpOnly; SameSite=Strict; Path=/; Max-Age=43200` (with a token file)"
              schema: {type: string}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Session"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "408": {$ref: "#/components/responses/Timeout"}
        "431": {$ref: "#/components/responses/HeadersTooLarge"}
        "503": {$ref: "#/components/responses/Unavailable"}
    get:
      tags: [service]
      operationId: getSession
      summary: The scope the request's credentials have (`none` without any; never 401).
      security: [{bearer: []}, {session: []}, {}]
      responses:
        "200":
          description: the current scope
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Session"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "408": {$ref: "#/components/responses/Timeout"}
        "431": {$ref: "#/components/responses/HeadersTooLarge"}
        "503": {$ref: "#/components/responses/Unavailable"}
    delete:
      tags: [service]
      operationId: closeSession
      summary: End the session of the request's cookie and clear the cookie.
      security: [{session: []}, {}]
      responses:
        "200":
          description: ended; the scope is now `none`
          headers:
            Set-Cookie:
              description: the cookie, expired
              schema: {type: string}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Session"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "408": {$ref: "#/components/responses/Timeout"}
        "431": {$ref: "#/components/responses/HeadersTooLarge"}
        "503": {$ref: "#/components/responses/Unavailable"}

  /api/v1/scenes:
    post:
      tags: [assets]
      operationId: uploadScene
      summary: Upload a scene.
      description: |
        A `.glb` (`model/gltf-binary`), a self-contained `.gltf` (buffers and
        images as `data:` URIs, `model/gltf+json`), or `multipart/form-data`
        with one `.gltf` or `.glb` and the files it names (flat file names, no
        folders; a file it does not name is a 422). The body is written to
        disk as it arrives, so its size does not cost the server memory; the
        server itself reads at most 64 MiB of glTF JSON. The upload is parsed in a child process with time and memory
        limits. The id is content-derived: the hex SHA-256 of the bytes for a
        single file; for several files, the SHA-256 of (name, NUL, decimal
        size, NUL, bytes) over the files sorted by name. The same upload gives
        the same id, and uploading it again changes nothing.
      requestBody:
        required: true
        content:
          model/gltf-binary:
            schema: {type: string, format: binary}
          model/gltf+json:
            schema: {type: string, format: binary}
            example: '{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],"meshes":[{"primitives":[{"attributes":{"POSITION":0},"material":0}]}],"materials":[{"emissiveFactor":[1,1,1]}],"buffers":[{"byteLength":36,"uri":"data:application/octet-stream;base64,AACAvwAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}],"bufferViews":[{"buffer":0,"byteLength":36}],"accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[-1,0,0],"max":[1,1,0]}]}'
          multipart/form-data:
            schema:
              type: object
              description: any field names; every part with a file name is a file of the scene
              additionalProperties: {type: string, format: binary}
      responses:
        "201":
          description: "stored (or already stored: the same answer)"
          headers:
            Location: {$ref: "#/components/headers/Location"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Scene"}
          links:
            GetScene:
              operationId: getScene
              parameters: {id: "$response.body#/id"}
            GetSceneData:
              operationId: getSceneData
              parameters: {id: "$response.body#/id"}
            SubmitJob:
              operationId: submitJob
              requestBody:
                scene: "$response.body#/id"
                width: 16
                height: 12
                spp: 4
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "413": {$ref: "#/components/responses/TooLarge"}
        "422": {$ref: "#/components/responses/Invalid"}
        "500": {$ref: "#/components/responses/Internal"}
        "507": {$ref: "#/components/responses/Storage"}
        "408": {$ref: "#/components/responses/Timeout"}
        "431": {$ref: "#/components/responses/HeadersTooLarge"}
        "503": {$ref: "#/components/responses/Unavailable"}

  /api/v1/scenes/{id}:
    parameters: [{$ref: "#/components/parameters/AssetId"}]
    get:
      tags: [assets]
      operationId: getScene
      summary: A stored scene's statistics (404 if the server does not have it).
      responses:
        "200":
          description: the scene
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Scene"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/NotFound"}
        "408": {$ref: "#/components/responses/Timeout"}
        "431": {$ref: "#/components/responses/HeadersTooLarge"}
        "503": {$ref: "#/components/responses/Unavailable"}
    delete:
      tags: [assets]
      operationId: deleteScene
      summary: Delete a stored scene (a `submit` token; 409 while a queued or running job uses it).
      description: |
        The scene's files go; ended jobs that used it keep their images.
        Assets have no owner (the same bytes are one asset), so any `submit`
        token may delete one.
      responses:
        "200":
          description: deleted
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Deleted"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/NotFound"}
        "409": {$ref: "#/components/responses/InUse"}
        "408": {$ref: "#/components/responses/Timeout"}
        "431": {$ref: "#/components/responses/HeadersTooLarge"}
        "503": {$ref: "#/components/responses/Unavailable"}

  /api/v1/scenes/{id}/data:
    parameters: [{$ref: "#/components/parameters/AssetId"}]
    get:
      tags: [assets]
      operationId: getSceneData
      summary: The scene's main file, as uploaded (for workers).
      responses:
        "200":
          description: the .glb or .gltf bytes
          content:
            model/gltf-binary:
              schema: {type: string, format: binary}
            model/gltf+json:
              schema: {type: string, format: binary}
        "206":
          description: "one byte range (`Range: bytes=A-B`, `A-`, `-N`), in the 200's media type; a list of ranges gets the whole body, 200"
          headers:
            Content-Range: {schema: {type: string}}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/NotFound"}
        "408": {$ref: "#/components/responses/Timeout"}
        "416": {$ref: "#/components/responses/RangeNotSatisfiable"}
        "431": {$ref: "#/components/responses/HeadersTooLarge"}
        "503": {$ref: "#/components/responses/Unavailable"}

  /api/v1/scenes/{id}/files/{name}:
    parameters:
      - {$ref: "#/components/parameters/AssetId"}
      - name: name
        in: path
        required: true
        description: one of the scene's `files`
        schema: {type: string}
    get:
      tags: [assets]
      operationId: getSceneFile
      summary: One file of a multi-file scene (for workers).
      responses:
        "200":
          description: the file's bytes
          content:
            application/octet-stream:
              schema: {type: string, format: binary}
        "206":
          description: "one byte range (`Range: bytes=A-B`, `A-`, `-N`), in the 200's media type; a list of ranges gets the whole body, 200"
          headers:
            Content-Range: {schema: {type: string}}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/NotFound"}
        "408": {$ref: "#/components/responses/Timeout"}
        "416": {$ref: "#/components/responses/RangeNotSatisfiable"}
        "431": {$ref: "#/components/responses/HeadersTooLarge"}
        "503": {$ref: "#/components/responses/Unavailable"}

  /api/v1/probes:
    post:
      tags: [assets]
      operationId: uploadProbe
      summary: Upload an environment probe (.hdr, .exr or .pfm).
      description: |
        The body is the file (`application/octet-stream`), or
        `multipart/form-data` whose last non-empty part is. The format is told
        by its magic bytes. Non-finite or negative texels are refused (422).
        The id is the hex SHA-256 of the bytes.
      requestBody:
        required: true
        content:
          application/octet-stream:
            schema: {type: string, format: binary}
            # A 1x1 PFM whose three floats are the bytes "AAAA" (12.08 each).
            example: "PF\n1 1\n-1.0\nAAAAAAAAAAAA"
          multipart/form-data:
            schema:
              type: object
              additionalProperties: {type: string, format: binary}
      responses:
        "201":
          description: "stored (or already stored: the same answer)"
          headers:
            Location: {$ref: "#/components/headers/Location"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Probe"}
          links:
            GetProbe:
              operationId: getProbe
              parameters: {id: "$response.body#/id"}
            GetProbeData:
              operationId: getProbeData
              parameters: {id: "$response.body#/id"}
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "413": {$ref: "#/components/responses/TooLarge"}
        "422": {$ref: "#/components/responses/Invalid"}
        "500": {$ref: "#/components/responses/Internal"}
        "507": {$ref: "#/components/responses/Storage"}
        "408": {$ref: "#/components/responses/Timeout"}
        "431": {$ref: "#/components/responses/HeadersTooLarge"}
        "503": {$ref: "#/components/responses/Unavailable"}

  /api/v1/probes/{id}:
    parameters: [{$ref: "#/components/parameters/AssetId"}]
    get:
      tags: [assets]
      operationId: getProbe
      summary: A stored probe's statistics (404 if the server does not have it).
      responses:
        "200":
          description: the probe
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Probe"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/NotFound"}
        "408": {$ref: "#/components/responses/Timeout"}
        "431": {$ref: "#/components/responses/HeadersTooLarge"}
        "503": {$ref: "#/components/responses/Unavailable"}
    delete:
      tags: [assets]
      operationId: deleteProbe
      summary: Delete a stored probe (a `submit` token; 409 while a queued or running job uses it).
      description: |
        The probe's files go; ended jobs that used it keep their images.
        Assets have no owner (the same bytes are one asset), so any `submit`
        token may delete one.
      responses:
        "200":
          description: deleted
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Deleted"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/NotFound"}
        "409": {$ref: "#/components/responses/InUse"}
        "408": {$ref: "#/components/responses/Timeout"}
        "431": {$ref: "#/components/responses/HeadersTooLarge"}
        "503": {$ref: "#/components/responses/Unavailable"}

  /api/v1/probes/{id}/data:
    parameters: [{$ref: "#/components/parameters/AssetId"}]
    get:
      tags: [assets]
      operationId: getProbeData
      summary: The probe's bytes, as uploaded (for workers).
      responses:
        "200":
          description: the file
          content:
            application/octet-stream:
              schema: {type: string, format: binary}
        "206":
          description: "one byte range (`Range: bytes=A-B`, `A-`, `-N`), in the 200's media type; a list of ranges gets the whole body, 200"
          headers:
            Content-Range: {schema: {type: string}}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/NotFound"}
        "408": {$ref: "#/components/responses/Timeout"}
        "416": {$ref: "#/components/responses/RangeNotSatisfiable"}
        "431": {$ref: "#/components/responses/HeadersTooLarge"}
        "503": {$ref: "#/components/responses/Unavailable"}

  /api/v1/jobs:
    post:
      tags: [jobs]
      operationId: submitJob
      summary: Submit a render job.
      description: |
        The job is cut into tiles (`tile` px) and progressive passes of 1, 1,
        2, 4, 8, ... samples per pixel (with `target_error`, 24, 32, 48, 64,
        ... past 16). Jobs go by `priority` (higher first),
        FIFO within a priority. The body must be `Content-Type:
        application/json` (415 otherwise). 400: not JSON, a wrong type or a missing
        field; 404: an unknown scene or probe; 413: a body over 1 MiB; 429:
        too many queued jobs (`--max-queued-jobs`, `--max-queued-jobs-per-token`);
        507: past `--max-storage-gb` (a job counts 68 bytes a pixel, 96 with `target_error`); 422: a
        value out of range (the server's `--max-size`, `--max-spp`, at most
        2^36 samples in all), an unknown field or choice, probe settings
        without a probe, or a probe intensity the renderer cannot represent.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: "#/components/schemas/JobSpec"}
      responses:
        "201":
          description: accepted; the answer is the job's status
          headers:
            Location: {$ref: "#/components/headers/Location"}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Job"}
          links:
            GetJob:
              operationId: getJob
              parameters: {id: "$response.body#/id"}
            JobEvents:
              operationId: jobEvents
              parameters: {id: "$response.body#/id"}
            JobPng:
              operationId: jobPng
              parameters: {id: "$response.body#/id"}
            JobExr:
              operationId: jobExr
              parameters: {id: "$response.body#/id"}
            CancelJob:
              operationId: cancelJob
              parameters: {id: "$response.body#/id"}
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/NotFound"}
        "413": {$ref: "#/components/responses/TooLarge"}
        "415": {$ref: "#/components/responses/UnsupportedMediaType"}
        "422": {$ref: "#/components/responses/Invalid"}
        "429": {$ref: "#/components/responses/TooManyJobs"}
        "507": {$ref: "#/components/responses/Storage"}
        "408": {$ref: "#/components/responses/Timeout"}
        "431": {$ref: "#/components/responses/HeadersTooLarge"}
        "503": {$ref: "#/components/responses/Unavailable"}
    get:
      tags: [jobs]
      operationId: listJobs
      summary: Every job the server knows, oldest first.
      responses:
        "200":
          description: the jobs
          content:
            application/json:
              schema:
                type: object
                required: [jobs]
                properties:
                  jobs:
                    type: array
                    items: {$ref: "#/components/schemas/Job"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "408": {$ref: "#/components/responses/Timeout"}
        "431": {$ref: "#/components/responses/HeadersTooLarge"}
        "503": {$ref: "#/components/responses/Unavailable"}

  /api/v1/jobs/{id}:
    parameters: [{$ref: "#/components/parameters/JobId"}]
    get:
      tags: [jobs]
      operationId: getJob
      summary: A job's status.
      responses:
        "200":
          description: the job
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Job"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/NotFound"}
        "408": {$ref: "#/components/responses/Timeout"}
        "431": {$ref: "#/components/responses/HeadersTooLarge"}
        "503": {$ref: "#/components/responses/Unavailable"}
    delete:
      tags: [jobs]
      operationId: cancelJob
      summary: Cancel a job (with `purge`, also remove it).
      description: |
        The job becomes `canceled` (an ended job stays as it is) and its
        worker slots go to the next job at once. The job, its status and its
        image so far stay available: cancelling does not delete, unless
        `purge` is given. A `submit` token may cancel only the jobs it
        submitted (403 `forbidden` otherwise); an `admin` token, any.
      parameters:
        - name: purge
          in: query
          description: "`1` (any value but `0` and `false`): also remove the job and its files at once; it is a 404 after"
          schema: {type: string}
      responses:
        "200":
          description: "the job after the cancel, or with `purge` `{id, purged: true}`"
          content:
            application/json:
              schema:
                oneOf:
                  - {$ref: "#/components/schemas/Job"}
                  - {$ref: "#/components/schemas/Purged"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/NotFound"}
        "408": {$ref: "#/components/responses/Timeout"}
        "431": {$ref: "#/components/responses/HeadersTooLarge"}
        "503": {$ref: "#/components/responses/Unavailable"}

  /api/v1/jobs/{id}/image.png:
    parameters: [{$ref: "#/components/parameters/JobId"}]
    get:
      tags: [jobs]
      operationId: jobPng
      summary: The current image as an sRGB PNG preview.
      description: |
        The mean of the samples so far, also while the job runs, scaled by
        2^exposure before sRGB encoding. Each pass's PNG is encoded once.
      parameters:
        - name: exposure
          in: query
          description: stops (default 0), between -64 and 64; else 400
          schema: {type: number, minimum: -64, maximum: 64}
        - name: pass
          in: query
          description: any value, ignored by the server; the page and the `preview` event use it to tell passes apart in caches
          schema: {}
      responses:
        "200":
          description: the PNG
          headers:
            Cache-Control: {$ref: "#/components/headers/NoStore"}
          content:
            image/png:
              schema: {type: string, format: binary}
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/NotFound"}
        "408": {$ref: "#/components/responses/Timeout"}
        "431": {$ref: "#/components/responses/HeadersTooLarge"}
        "503": {$ref: "#/components/responses/Unavailable"}

  /api/v1/jobs/{id}/samples.png:
    parameters: [{$ref: "#/components/parameters/JobId"}]
    get:
      tags: [jobs]
      operationId: jobSamplesPng
      summary: Where the samples went, as a heat map PNG.
      description: |
        Samples per pixel so far, dark blue (1) through green to yellow (the
        job's spp), on a log2 scale; black where a pixel has none yet. A
        target-error job's 8x8 blocks (and the two checkerboard halves of a
        block) stop at different passes; the EXR's `samples` channel holds the counts.
      responses:
        "200":
          description: the PNG
          headers:
            Cache-Control: {$ref: "#/components/headers/NoStore"}
          content:
            image/png:
              schema: {type: string, format: binary}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/NotFound"}
        "408": {$ref: "#/components/responses/Timeout"}
        "431": {$ref: "#/components/responses/HeadersTooLarge"}
        "503": {$ref: "#/components/responses/Unavailable"}

  /api/v1/jobs/{id}/image.exr:
    parameters: [{$ref: "#/components/parameters/JobId"}]
    get:
      tags: [jobs]
      operationId: jobExr
      summary: The current image as a linear float32 RGB OpenEXR.
      description: |
        The mean of the samples so far, also while the job runs. A done job's
        EXR is bit-identical whatever the number of workers, the tile order,
        crashes and restarts. The attribute `tessera:nonfinite_samples` counts
        the samples left out because they were not finite. A job with a
        `target_error` or a `time_limit_s` has a `samples` channel (samples per
        pixel), a target-error job `tessera:target_error`; a done job's has
        `tessera:stop_reason` and `tessera:error_estimate`.
      responses:
        "200":
          description: the EXR
          headers:
            Cache-Control: {$ref: "#/components/headers/NoStore"}
          content:
            image/x-exr:
              schema: {type: string, format: binary}
        "206":
          description: "one byte range (`Range: bytes=A-B`, `A-`, `-N`), in the 200's media type; a list of ranges gets the whole body, 200"
          headers:
            Content-Range: {schema: {type: string}}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/NotFound"}
        "408": {$ref: "#/components/responses/Timeout"}
        "416": {$ref: "#/components/responses/RangeNotSatisfiable"}
        "431": {$ref: "#/components/responses/HeadersTooLarge"}
        "503": {$ref: "#/components/responses/Unavailable"}

  /api/v1/jobs/{id}/events:
    parameters: [{$ref: "#/components/parameters/JobId"}]
    get:
      tags: [jobs]
      operationId: jobEvents
      summary: The job's progress as Server-Sent Events.
      description: |
        Events, replayed from the job's first: `progress` and `preview` after
        each completed pass, then one of `done`, `failed` or `canceled`, after
        which the stream ends. The `data` of each is one JSON object: the
        stream's schema describes one event (`JobEventMessage`). Event ids are
        `<server start>-<index>`; a client that sends the last one back as
        `Last-Event-ID` resumes after it (an id from another run of the server
        starts over). After an ended job's last event the answer is 204, which
        stops an EventSource from reconnecting. A comment line
        (`: keep-alive`) is sent every second while nothing happens
        (`--event-keepalive-ms`). At most `--max-event-streams` (2048) streams
        are open at once and `--max-event-streams-per-client` (32) from one
        address; more get 503 with `Retry-After`.
      parameters:
        - name: Last-Event-ID
          in: header
          description: the id of the last event the client received
          schema: {type: string}
      responses:
        "200":
          description: the event stream
          headers:
            Cache-Control: {$ref: "#/components/headers/NoStore"}
          content:
            text/event-stream:
              schema: {$ref: "#/components/schemas/JobEventMessage"}
        "204":
          description: the job has ended and `Last-Event-ID` named its last event
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/NotFound"}
        "503": {$ref: "#/components/responses/Unavailable"}
        "408": {$ref: "#/components/responses/Timeout"}
        "431": {$ref: "#/components/responses/HeadersTooLarge"}

  /api/v1/workers:
    get:
      tags: [farm]
      operationId: listWorkers
      summary: The queue and the workers the server knows, with heartbeats.
      responses:
        "200":
          description: the workers
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Workers"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "408": {$ref: "#/components/responses/Timeout"}
        "431": {$ref: "#/components/responses/HeadersTooLarge"}
        "503": {$ref: "#/components/responses/Unavailable"}

  /healthz:
    get:
      tags: [service]
      operationId: health
      summary: Liveness (never needs a token).
      security: []
      responses:
        "403": {$ref: "#/components/responses/Forbidden"}
        "200":
          description: "`ok`"
          content:
            text/plain:
              schema: {type: string, const: "ok\n"}
        "408": {$ref: "#/components/responses/Timeout"}
        "431": {$ref: "#/components/responses/HeadersTooLarge"}
        "503": {$ref: "#/components/responses/Unavailable"}

  /metrics:
    get:
      tags: [service]
      operationId: metrics
      summary: Prometheus text format (jobs by state, samples, workers, queue, unwritten files).
      responses:
        "200":
          description: the metrics
          content:
            text/plain:
              schema: {type: string}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "408": {$ref: "#/components/responses/Timeout"}
        "431": {$ref: "#/components/responses/HeadersTooLarge"}
        "503": {$ref: "#/components/responses/Unavailable"}

  /:
    get:
      tags: [service]
      operationId: page
      summary: The web page (never needs a token; it asks for one if the API does).
      security: []
      responses:
        "403": {$ref: "#/components/responses/Forbidden"}
        "200":
          description: index.html
          content:
            text/html:
              schema: {type: string}
        "408": {$ref: "#/components/responses/Timeout"}
        "431": {$ref: "#/components/responses/HeadersTooLarge"}
        "503": {$ref: "#/components/responses/Unavailable"}

  /{file}:
    parameters:
      - name: file
        in: path
        required: true
        description: a file of the page (`app.js`, `style.css`, ...)
        schema: {type: string, pattern: "^[A-Za-z0-9_.-]+$", minLength: 1}
    get:
      tags: [service]
      operationId: pageFile
      summary: The page's own files.
      security: []
      responses:
        "200":
          description: the file
          content:
            text/html: {schema: {type: string}}
            text/javascript: {schema: {type: string}}
            text/css: {schema: {type: string}}
            image/svg+xml: {schema: {type: string}}
            image/png: {schema: {type: string, format: binary}}
            application/octet-stream: {schema: {type: string, format: binary}}
            text/plain:
              description: "`/healthz` and `/metrics`, which this pattern also names"
              schema: {type: string}
        "206":
          description: "one byte range (`Range: bytes=A-B`, `A-`, `-N`), in the 200's media type; a list of ranges gets the whole body, 200"
          headers:
            Content-Range: {schema: {type: string}}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/NotFound"}
        "408": {$ref: "#/components/responses/Timeout"}
        "416": {$ref: "#/components/responses/RangeNotSatisfiable"}
        "431": {$ref: "#/components/responses/HeadersTooLarge"}
        "503": {$ref: "#/components/responses/Unavailable"}

components:
  securitySchemes:
    bearer:
      type: http
      scheme: bearer
      description: the contents of the server's `--token-file` (needed only when it has one)
    session:
      type: apiKey
      in: cookie
      name: tessera_session
      description: "the page's session (POST /api/v1/session): HttpOnly, SameSite=Strict, 12 hours; it stands for the token it was opened with"

  parameters:
    AssetId:
      name: id
      in: path
      required: true
      description: a content id (64 lowercase hex digits)
      schema: {type: string}
    JobId:
      name: id
      in: path
      required: true
      description: a job id (`j` and 15 hex digits)
      schema: {type: string}

  headers:
    Location:
      description: the path of the resource made
      schema: {type: string}
    NoStore:
      description: "`no-store`: the image changes while the job runs"
      schema: {type: string, const: no-store}

  responses:
    BadRequest:
      description: malformed (not JSON, a wrong type, a missing field, an empty body)
      content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
    Unauthorized:
      description: the server has a token and the request did not carry it
      headers:
        WWW-Authenticate: {schema: {type: string, const: Bearer}}
      content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
    Forbidden:
      description: "`forbidden` (the token's scope is too small), `cross_origin` (a POST or DELETE from another origin) or `host_not_allowed` (a Host header the server does not answer to)"
      content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
    Timeout:
      description: the headers or the body came too slowly (`--header-timeout-ms`, `--body-timeout-ms`); the connection is closed
      content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
    InUse:
      description: a queued or running job uses the asset; the message names it
      content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
    UnsupportedMediaType:
      description: the body is not `application/json`
      content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
    RangeNotSatisfiable:
      description: the `Range` starts past the end of the bytes
      content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
    TooManyJobs:
      description: too many jobs are queued, in all or for this token (`--max-queued-jobs`, `--max-queued-jobs-per-token`)
      content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
    HeadersTooLarge:
      description: the request line and headers are past `--max-header-kb` or `--max-headers`
      content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
    NotFound:
      description: no such job, scene, probe, file or endpoint
      content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
    TooLarge:
      description: the body is larger than the server accepts
      content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
    Invalid:
      description: well-formed but out of range, or a file the server cannot use
      content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
    Internal:
      description: the server failed (for an upload, a broken installation that cannot validate it)
      content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
    Unavailable:
      description: too many connections (in all or from this address), event streams or uploads waiting for a validation; try again after `Retry-After` seconds (or poll, for a stream)
      headers:
        Retry-After: {schema: {type: string}}
      content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
    Storage:
      description: "`storage`: the data disk refuses writes (full, read-only), or `quota`: past `--max-storage-gb` (the message says how much is used); nothing was stored"
      content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}

  schemas:
    Error:
      type: object
      required: [error]
      properties:
        error:
          type: object
          required: [code, message]
          properties:
            code:
              type: string
              enum: [bad_request, unauthorized, forbidden, cross_origin, host_not_allowed, not_found,
                     method_not_allowed, timeout, in_use, too_large, unsupported_media_type, range_not_satisfiable,
                     invalid, too_many_jobs, headers_too_large, internal, unavailable, storage, quota, error]
            message: {type: string, minLength: 1}

    Session:
      type: object
      required: [scope, token_required]
      properties:
        scope: {type: string, enum: [none, view, submit, admin]}
        token_required: {type: boolean, description: whether the server has a token file}
    Deleted:
      type: object
      required: [id, deleted]
      properties:
        id: {type: string}
        deleted: {const: true}
    Purged:
      type: object
      required: [id, purged]
      properties:
        id: {type: string}
        purged: {const: true}

    Scene:
      type: object
      required: [id, file, triangles, emitters, cameras, warnings, files]
      properties:
        id: {type: string, pattern: "^[0-9a-f]{64}$", description: the content id}
        file: {type: string, description: the main file's name}
        triangles: {type: integer, minimum: 0}
        emitters: {type: integer, minimum: 0, description: emissive triangles and punctual lights}
        cameras: {type: integer, minimum: 0}
        warnings:
          type: array
          items: {type: string}
          description: each feature the renderer ignores or repairs, once
        files: {type: array, items: {type: string}, description: every stored file of the scene}

    Probe:
      type: object
      required: [id, file, width, height, mapping]
      properties:
        id: {type: string, pattern: "^[0-9a-f]{64}$"}
        file: {type: string}
        width: {type: integer, minimum: 1}
        height: {type: integer, minimum: 1}
        mapping: {type: string, enum: [latlong, angular], description: the default by aspect ratio}
        brightest_texel: {type: number, description: at intensity 1 (absent for probes stored by old servers)}
        luminance_integral:
          type: object
          description: the luminance integrated over the sphere at intensity 1, per mapping the size allows
          additionalProperties: {type: number}

    Camera:
      type: object
      additionalProperties: false
      required: [position, look_at]
      properties:
        position: {$ref: "#/components/schemas/Vec3"}
        look_at: {$ref: "#/components/schemas/Vec3"}
        up: {$ref: "#/components/schemas/Vec3"}
        yfov_deg: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 180, default: 45}
    Vec3:
      type: array
      minItems: 3
      maxItems: 3
      items: {type: number, minimum: -1.0e+12, maximum: 1.0e+12}

    JobSpec:
      type: object
      additionalProperties: false
      required: [scene, width, height, spp]
      properties:
        scene: {type: string, description: a scene id}
        probe: {type: string, description: "a probe id (none: black environment)"}
        width: {type: integer, minimum: 1, maximum: 8192, description: "pixels (the maximum is the server's --max-size)"}
        height: {type: integer, minimum: 1, maximum: 8192}
        spp: {type: integer, minimum: 1, maximum: 65536, description: "samples per pixel (the maximum is --max-spp)"}
        strategy: {type: string, enum: [mis, bsdf, light], default: mis}
        mis_heuristic: {type: string, enum: [balance, power], default: balance}
        sampler: {type: string, enum: [sobol, independent], default: sobol}
        seed: {type: integer, minimum: 0, maximum: 4611686018427387904, default: 0}
        tile: {type: integer, minimum: 8, maximum: 256, default: 32}
        priority: {type: integer, minimum: -1000000, maximum: 1000000, default: 0}
        max_depth: {type: integer, minimum: 0, maximum: 100000, default: 256}
        rr_depth: {type: integer, minimum: 0, maximum: 100000, default: 3}
        light_units: {type: string, enum: [photometric, watts], default: photometric}
        light_sampler: {type: string, enum: [power, tree], default: power}
        triangle_sampling: {type: string, enum: [area, solid_angle, auto], default: auto}
        mis_compensation: {type: boolean, default: true}
        mis_allocation: {type: string, enum: [even, adaptive], default: even, description: "under mis: a light sample at every vertex, or at a rate per 8x8 block chosen from a pilot"}
        target_error:
          type: number
          minimum: 1.0e-9
          maximum: 1
          description: |
            aim the image's estimated relative MSE (the quantity of
            `error_estimate`) at this, stopping each 8x8 block of pixels where
            more samples would lower it less than elsewhere; `spp` is then the
            cap. The image is the same bits under any schedule, with any `tile`
            (which must be a multiple of 8, 422 otherwise) and offline
            (docs/adaptive.md). Not with `mis_allocation` `adaptive` (422)
        time_limit_s:
          type: number
          exclusiveMinimum: 0
          maximum: 2592000
          description: end the job `done`, with what it has, once it has run this long; its tasks in flight are dropped
        camera: {$ref: "#/components/schemas/Camera"}
        probe_mapping: {type: string, enum: [latlong, angular], description: "default by aspect ratio; needs a probe"}
        probe_rotation_deg: {type: number, minimum: -3.4e+38, maximum: 3.4e+38, default: 0, description: about +Y; needs a probe}
        probe_intensity: {type: number, minimum: 0, maximum: 3.4e+38, default: 1, description: needs a probe}

    Job:
      type: object
      required: [id, state, scene, width, height, spp, strategy, mis_heuristic, sampler, seed, tile, priority,
                 max_depth, rr_depth, light_units, light_sampler, triangle_sampling, mis_compensation, mis_allocation,
                 samples_done, samples_saved, passes_done, passes_total, tiles_done, tiles_total, elapsed_s, error,
                 nonfinite_samples, duplicates_dropped, error_estimate, eta_s, samples_mean, tiles_active, stop_reason]
      properties:
        id: {type: string}
        state: {$ref: "#/components/schemas/JobState"}
        scene: {type: string}
        probe: {type: string}
        width: {type: integer}
        height: {type: integer}
        spp: {type: integer}
        strategy: {type: string, enum: [mis, bsdf, light]}
        mis_heuristic: {type: string, enum: [balance, power]}
        sampler: {type: string, enum: [sobol, independent]}
        seed: {type: integer}
        tile: {type: integer}
        priority: {type: integer}
        max_depth: {type: integer}
        rr_depth: {type: integer}
        light_units: {type: string, enum: [photometric, watts]}
        light_sampler: {type: string, enum: [power, tree]}
        triangle_sampling: {type: string, enum: [area, solid_angle, auto]}
        mis_compensation: {type: boolean}
        mis_allocation: {type: string, enum: [even, adaptive]}
        target_error: {type: number, description: only when the job has one}
        time_limit_s: {type: number, description: only when the job has one}
        camera:
          type: object
          required: [position, look_at, up, yfov_deg]
        probe_mapping: {type: [string, "null"], enum: [latlong, angular, null]}
        probe_rotation_deg: {type: number}
        probe_intensity: {type: number}
        samples_done: {type: integer, minimum: 0, description: samples per pixel in the film now}
        samples_saved: {type: integer, minimum: 0, description: "samples per pixel in the checkpoint on disk: what a server crash now would keep"}
        passes_done: {type: integer, minimum: 0}
        passes_total: {type: integer, minimum: 1}
        tiles_done: {type: integer, minimum: 0, description: tasks (tile x pass) accepted}
        tiles_total: {type: integer, minimum: 1, description: tasks in all}
        elapsed_s: {type: number, minimum: 0, description: seconds spent running (queued time not counted)}
        error: {type: [string, "null"], description: why the job failed}
        nonfinite_samples: {type: integer, minimum: 0, description: samples left out because they were not finite}
        duplicates_dropped: {type: integer, minimum: 0, description: results that came twice (a retried task)}
        error_estimate: {$ref: "#/components/schemas/ErrorEstimate"}
        eta_s: {type: [number, "null"], minimum: 0, description: "seconds to the end at the job's rate so far (a target-error job: from each tile's estimate falling as 1/n); null when unknown or ended"}
        samples_mean: {type: number, minimum: 0, description: samples per pixel over the whole image (a target-error job's differ from tile to tile)}
        tiles_active: {type: integer, minimum: 0, description: tiles that still want passes}
        stop_reason: {type: [string, "null"], enum: [spp, target_error, time_limit, null], description: "why a done job ended: every tile reached the spp cap (or, with a target, some did), every tile met the target, or the time limit"}

    JobState:
      type: string
      enum: [queued, running, done, failed, canceled]

    JobEventMessage:
      description: one Server-Sent Event of GET /api/v1/jobs/{id}/events, its `data` a JSON object
      oneOf:
        - {$ref: "#/components/schemas/ProgressMessage"}
        - {$ref: "#/components/schemas/PreviewMessage"}
        - {$ref: "#/components/schemas/EndMessage"}
    ProgressMessage:
      type: object
      required: [event, data, id]
      properties:
        event: {const: progress}
        id: {$ref: "#/components/schemas/EventId"}
        data: {type: string, contentMediaType: application/json, contentSchema: {$ref: "#/components/schemas/ProgressEvent"}}
    PreviewMessage:
      type: object
      required: [event, data, id]
      properties:
        event: {const: preview}
        id: {$ref: "#/components/schemas/EventId"}
        data: {type: string, contentMediaType: application/json, contentSchema: {$ref: "#/components/schemas/PreviewEvent"}}
    EndMessage:
      type: object
      required: [event, data, id]
      properties:
        event: {type: string, enum: [done, failed, canceled]}
        id: {$ref: "#/components/schemas/EventId"}
        data: {type: string, contentMediaType: application/json, contentSchema: {$ref: "#/components/schemas/EndEvent"}}
    EventId:
      type: string
      pattern: "^[0-9]+-[0-9]+$"
      description: "`<server start>-<index>`: send it back as Last-Event-ID to resume after it"

    ErrorEstimate:
      type: [number, "null"]
      minimum: 0
      description: |
        the image's estimated relative MSE, mean over pixels and channels of
        (x - ref)^2 / (ref^2 + 0.01) estimated without a reference: for each
        tile's last pass, with A the mean of the n_A samples before it and B
        the mean of its n_B, (A - B)^2 n_A n_B / n^2 / (mean^2 + 0.01); null
        before the second pass. docs/adaptive.md
    ProgressEvent:
      type: object
      required: [job, pass, passes, samples_per_pixel, samples_mean, spp, elapsed_s, error_estimate, eta_s, tiles_done,
                 tiles_total, tiles_active]
      properties:
        job: {type: string}
        pass: {type: integer, minimum: 1, description: passes complete}
        passes: {type: integer, minimum: 1}
        samples_per_pixel: {type: integer, minimum: 1, description: "samples per pixel of the tiles still rendering"}
        samples_mean: {type: number, minimum: 0, description: samples per pixel over the whole image}
        spp: {type: integer, minimum: 1, description: the job's spp (the cap of a target-error job)}
        elapsed_s: {type: number, minimum: 0}
        error_estimate: {$ref: "#/components/schemas/ErrorEstimate"}
        target_error: {type: number, description: only when the job has one}
        eta_s: {type: [number, "null"], minimum: 0, description: seconds to the end at the job's rate so far; null when unknown}
        tiles_done: {type: integer, minimum: 0}
        tiles_total: {type: integer, minimum: 1, description: "tasks of the whole schedule (a target-error job's are at most that)"}
        tiles_active: {type: integer, minimum: 0, description: tiles that still want passes}
    PreviewEvent:
      type: object
      required: [job, pass, samples_per_pixel, png]
      properties:
        job: {type: string}
        pass: {type: integer, minimum: 1}
        samples_per_pixel: {type: integer, minimum: 1}
        png: {type: string, description: the path of this pass's PNG}
    EndEvent:
      type: object
      required: [job, state, elapsed_s, samples_per_pixel]
      description: "`done`, `failed` or `canceled`; the last event of a stream"
      properties:
        job: {type: string}
        state: {type: string, enum: [done, failed, canceled]}
        elapsed_s: {type: number, minimum: 0}
        samples_per_pixel: {type: integer, minimum: 0}
        error: {type: string, description: "`failed` only: why"}
        stop_reason: {type: string, enum: [spp, target_error, time_limit], description: "`done` only: why it ended"}
        error_estimate: {type: number, minimum: 0, description: the image's estimated relative MSE at the end, when known}
        samples_mean: {type: number, minimum: 0, description: samples per pixel over the whole image}

    Workers:
      type: object
      required: [queue, workers]
      properties:
        queue: {type: string, enum: [embedded, redis]}
        queue_url: {type: string, description: "redis only: where farm workers join"}
        workers:
          type: array
          items: {$ref: "#/components/schemas/Worker"}
    Worker:
      type: object
      required: [id, host, pid, threads, alive, seconds_since_heartbeat, busy_task, tasks_done, tasks_held, restarts]
      properties:
        id: {type: string}
        host: {type: string}
        pid: {type: integer, minimum: 0}
        threads: {type: integer, minimum: 0}
        alive: {type: boolean}
        seconds_since_heartbeat: {type: number}
        busy_task: {type: string, description: "the task it renders (`JOB/PASS/TILE`), empty when idle"}
        tasks_done: {type: integer, minimum: 0}
        tasks_held: {type: integer, minimum: 0}
        restarts: {type: integer, minimum: 0}
