openapi: 3.0.3
info:
  title: motexd
  version: "1.0"
  description: |
    motexd holds a library of motion textures and streams endless, seamless random animation
    from them. Animation responses are motex streams (`application/vnd.motex.stream`, see
    STREAM.md). Every response carries an `X-Request-Id` header. Every error body is an `Error`.

    Write endpoints (PUT/DELETE textures, library reload) need `Authorization: Bearer <token>`
    (the content of motexd's `--token-file`); without a token file they answer 403.

    Texture removal: live streams on a removed texture end with END reason `texture_removed` at
    their next frame; `frames?n=N` responses already being written finish their copy. Replacing
    a texture never interrupts streams: they keep the version they started with. Removing an id
    ends the streams of every version of it, those replaced before included. Of concurrent PUTs
    of a new id exactly one answers 201, the others 200 (`replaced: true`).

    Cross-origin pages (CORS, motexd `--cors-origins LIST`: comma list of origins or `*`;
    default none): for a `/v1` request whose `Origin` is listed, every answer carries
    `Access-Control-Allow-Origin` (that origin, or `*` when the list holds `*`), `Vary: Origin`,
    `Access-Control-Allow-Methods: GET, HEAD, POST, PUT, DELETE, OPTIONS`,
    `Access-Control-Allow-Headers: Authorization, Content-Type, Range, If-None-Match`,
    `Access-Control-Expose-Headers` (X-Motex-Seed, X-Motex-Version, X-Motex-Cursor,
    X-Motex-Next-Index, X-Motex-Start-Index, X-Request-Id, ETag, Location, Retry-After,
    Content-Range, Accept-Ranges, Content-Length) and `Access-Control-Max-Age: 600`. A preflight
    `OPTIONS` on any `/v1` path is 204 for a listed origin (no token needed) and 403
    `origin_not_allowed` for another (no CORS fields); an unlisted origin's other requests are
    answered as usual, without CORS fields. CORS never replaces the token: writes still answer
    401/403 without it. Without `--cors-origins`, no CORS fields and `OPTIONS` is 404.

    Request limits (motexd flags, README "The daemon"), answered before any body is buffered:
    a head over --max-header-bytes or with more than --max-header-count fields is 431; a request
    body with a Content-Encoding is 415 (never inflated); a body over --max-body-bytes
    (uploads: --max-upload-bytes), chunked or not, is 413; a POST without Content-Length or
    Transfer-Encoding has an empty body. These early answers are the `Error` JSON too, with
    `Connection: close`.
servers:
  - url: http://127.0.0.1:8080
components:
  securitySchemes:
    bearer:
      type: http
      scheme: bearer
  parameters:
    TextureId:
      name: id
      in: path
      required: true
      description: "[A-Za-z0-9._-]{1,128}, not starting with '.'"
      schema: {type: string, pattern: "^[A-Za-z0-9_-][A-Za-z0-9._-]{0,127}$"}
    SessionId:
      name: sid
      in: path
      required: true
      schema: {type: string}
    N:
      name: n
      in: query
      required: true
      description: Frames to send, 1 .. max frames (default limit 10000).
      schema: {type: integer, minimum: 1, maximum: 10000}
    Seed:
      name: seed
      in: query
      description: >-
        Unsigned 64-bit decimal. Ignored when `cursor` is given. Without it motexd draws a seed
        from the kernel's CSPRNG (getrandom), so clients that omit it play independent sequences;
        the seed used is reported in HELLO `seed` and the `X-Motex-Seed` header, and replays the run.
      schema: {type: string, pattern: "^[0-9]{1,20}$"}
    Cursor:
      name: cursor
      in: query
      description: A cursor from a CURSOR/END message or `X-Motex-Cursor`; continues exactly at its next_index. Must be for the texture's current version, and made by a motexd with the same cursor key (`--cursor-key-file`; cursors carry a MAC). Opaque; its length (87 characters today) may change.
      schema: {type: string}
    Fps:
      name: fps
      in: query
      description: Live stream rate, min fps .. max fps (defaults 1 .. 120). Default the texture's fps.
      schema: {type: number, minimum: 1, maximum: 120}
    Batch:
      name: batch
      in: query
      description: >-
        Live streams: frames per write, 1 .. 8 (default 1). A batch of K frames is sent when its
        first frame is due, so the others arrive up to (K - 1) / fps early: play frames at their
        index's time, not on arrival. K times fewer sends per stream (the server's cost per frame
        is mostly the kernel's per send); a transition posted meanwhile starts after the frames
        already sent. HELLO `batch` says K when it is above 1.
      schema: {type: integer, minimum: 1, maximum: 8}
    Encoding:
      name: encoding
      in: query
      description: >-
        FRAME payloads: `draco` (absolute quantized float positions), `delta` (a key frame of
        int32 grid coordinates, then grid differences; about a third of the bytes) or `weights`
        (each frame as at most 4 (source frame, weight) terms, <= 36 bytes whatever the vertex
        count; HELLO `basis` names the source frames to weigh, GET .../basis); see STREAM.md
        "Frame encodings". `delta` needs a texture built with a grid (`encodings` lists it);
        `delta` and `weights` need format=stream; otherwise 400 naming `encoding`. A new
        encoding is not a new stream version: a client that does not ask never gets it.
      schema: {type: string, enum: [draco, delta, weights], default: draco}
  headers:
    Cursor:
      description: Final cursor of a frames response (the start cursor for live streams).
      schema: {type: string}
    Version:
      description: Texture version (32 hex).
      schema: {type: string}
    NextIndex:
      description: Stream index after the last frame of the response.
      schema: {type: integer}
    RetryAfter:
      schema: {type: integer}
    Seed:
      description: The seed this response plays (drawn at random when the request had none).
      schema: {type: string}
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
              description: bad_parameter, bad_request, bad_texture, bad_archive, bad_input, not_found, gone, unauthorized, forbidden, conflict, too_large, unsupported_media_type, range_not_satisfiable, origin_not_allowed, header_too_large, too_many_headers, too_many_sessions, unavailable, internal
            parameter: {type: string, description: "The parameter at fault (n, seed, fps, batch, cursor, id, texture, to, body, format, session)"}
            message: {type: string}
            request_id: {type: string, description: "The X-Request-Id of the request"}
    TextureSummary:
      type: object
      properties:
        id: {type: string}
        frames: {type: integer}
        vertices: {type: integer}
        fps: {type: number}
        transitions: {type: integer, description: number of transitions}
        version: {type: string}
        bytes: {type: integer}
        encodings: {type: array, items: {type: string, enum: [draco, delta, weights]}, description: frame encodings this texture can stream}
    TransitionRecord:
      type: object
      properties:
        from: {type: integer}
        landing: {type: integer}
        steps: {type: integer}
        kind: {type: string, enum: [cut, spline, blend, braked, retrace]}
        cost: {type: number}
    TextureDetail:
      allOf:
        - $ref: "#/components/schemas/TextureSummary"
        - type: object
          properties:
            transitions:
              type: array
              description: In the detail, the transition records (the count is transition_count).
              items: {$ref: "#/components/schemas/TransitionRecord"}
            transition_count: {type: integer}
            name: {type: string}
            metadata: {type: object}
            playable_frames: {type: integer}
            topology: {type: string, example: /v1/textures/flag/topology}
            heatmap: {type: string, example: /v1/textures/flag/heatmap.png}
            basis: {type: string, example: "/v1/textures/flag/basis?version=3f2a...", description: "the source frames of encoding=weights, versioned URL"}
    Job:
      type: object
      properties:
        id: {type: string}
        texture: {type: string}
        state: {type: string, enum: [queued, running, done, failed]}
        stage: {type: string}
        progress: {type: number, minimum: 0, maximum: 1}
        error: {type: string, nullable: true}
        replica: {type: string, description: "the replica running the job, host/pid"}
        updated_at: {type: number, description: "answered from another replica's shared state (DIR/.jobs/ID.json): when it last wrote it, seconds since the epoch (heartbeat every 5 s while queued or running)"}
        stale: {type: boolean, description: "true: the replica running the job stopped reporting it for over 30 s (it died or lost the library); state is then failed"}
    Session:
      type: object
      properties:
        session: {type: string}
        texture: {type: string}
        version: {type: string}
        seed: {type: string}
        index: {type: integer, description: stream index of the session's next frame}
        cursor: {type: string}
        streaming: {type: boolean}
  responses:
    BadRequest:
      description: Bad parameter
      content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
    NotFound:
      description: Unknown texture / session / job
      content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
    Unauthorized:
      description: Missing or invalid bearer token (header WWW-Authenticate)
      content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
    Forbidden:
      description: Writes are disabled (no --token-file)
      content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
    Unavailable:
      description: Too many streams / sessions, or shutting down
      headers: {Retry-After: {$ref: "#/components/headers/RetryAfter"}}
      content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
    Stream:
      description: A motex stream (STREAM.md)
      headers:
        X-Motex-Cursor: {$ref: "#/components/headers/Cursor"}
        X-Motex-Version: {$ref: "#/components/headers/Version"}
        X-Motex-Next-Index: {$ref: "#/components/headers/NextIndex"}
        X-Motex-Seed: {$ref: "#/components/headers/Seed"}
      content:
        application/vnd.motex.stream:
          schema: {type: string, format: binary}
paths:
  /healthz:
    get:
      summary: Liveness
      responses: {"200": {description: alive}}
  /readyz:
    get:
      summary: Readiness (200 once the library is loaded, 503 while stopping)
      responses:
        "200": {description: ready}
        "503": {$ref: "#/components/responses/Unavailable"}
  /metrics:
    get:
      summary: Prometheus metrics
      description: >-
        Prometheus text format 0.0.4; every metric with its type in README.md, "Metrics".
        motexd_build_info{version,commit}, motexd_sessions, motexd_streams_active, motexd_streams_total,
        motexd_frames_sent_total, motexd_sent_bytes_total, motexd_stream_frame_lateness_seconds (histogram),
        motexd_morph_cache_hits_total, motexd_morph_cache_misses_total, motexd_morph_cache_bytes,
        motexd_morph_cache_entries, motexd_response_cache_hits_total, motexd_response_cache_misses_total,
        motexd_response_cache_bytes, motexd_textures, motexd_jobs{state}, motexd_library_reloads_total{trigger}, motexd_requests_total{code},
        motexd_http_request_duration_seconds{method,route,status_class} (histogram; route is the pattern,
        e.g. /v1/textures/{id}/stream), process_cpu_seconds_total, process_resident_memory_bytes,
        process_virtual_memory_bytes, process_open_fds, process_max_fds, process_start_time_seconds
      responses:
        "200": {description: metrics, content: {text/plain: {schema: {type: string}}}}
  /:
    get:
      summary: The web viewer (static files from --web-root), or a page saying it is not built
      responses: {"200": {description: HTML}}
  /v1/textures:
    get:
      summary: List textures
      responses:
        "200":
          description: textures
          content:
            application/json:
              schema:
                type: object
                properties:
                  textures: {type: array, items: {$ref: "#/components/schemas/TextureSummary"}}
  /v1/textures/{id}:
    parameters: [{$ref: "#/components/parameters/TextureId"}]
    get:
      summary: One texture, with metadata and transitions
      responses:
        "200": {description: texture, content: {application/json: {schema: {$ref: "#/components/schemas/TextureDetail"}}}}
        "400": {$ref: "#/components/responses/BadRequest"}
        "404": {$ref: "#/components/responses/NotFound"}
    put:
      summary: Upload a texture (.mtex), or a source animation to build (.glb, tar of .obj frames)
      description: |
        The body is recognised by its magic: `MOTEXTEX` (.mtex: validated, written atomically to
        DIR/id.mtex and swapped in; 201 new, 200 replaced), `glTF` (.glb) or a ustar archive
        of .obj frames (202 with a build job). Archives are extracted safely: absolute paths,
        `..`, links and devices are rejected; only regular *.obj members are used.
      security: [{bearer: []}]
      parameters:
        - name: fps
          in: query
          description: Frame rate of OBJ input / sampling rate of glTF (default 30)
          schema: {type: number}
      requestBody:
        required: true
        content:
          application/octet-stream: {schema: {type: string, format: binary}}
      responses:
        "200": {description: replaced, content: {application/json: {schema: {$ref: "#/components/schemas/TextureSummary"}}}}
        "201": {description: created, content: {application/json: {schema: {$ref: "#/components/schemas/TextureSummary"}}}}
        "202":
          description: build job queued (header Location /v1/jobs/{id})
          content: {application/json: {schema: {$ref: "#/components/schemas/Job"}}}
        "400": {$ref: "#/components/responses/BadRequest"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "413": {description: over --max-upload-bytes, content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}}
        "415": {description: not a .mtex, .glb or tar, content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}}
    delete:
      summary: Remove a texture (file and entry)
      security: [{bearer: []}]
      responses:
        "200": {description: removed}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
        "404": {$ref: "#/components/responses/NotFound"}
  /v1/textures/{id}/topology:
    parameters: [{$ref: "#/components/parameters/TextureId"}]
    get:
      summary: The topology Draco mesh (index buffer clients keep)
      responses:
        "200":
          description: Draco mesh
          headers: {X-Motex-Version: {$ref: "#/components/headers/Version"}}
          content: {application/octet-stream: {schema: {type: string, format: binary}}}
        "404": {$ref: "#/components/responses/NotFound"}
  /v1/textures/{id}/basis:
    parameters: [{$ref: "#/components/parameters/TextureId"}]
    get:
      summary: Every source frame, for clients of encoding=weights (stream format)
      description: >-
        A stream (STREAM.md "The basis"): preamble, HELLO with `"basis": true`, `"count"` (the
        source frames F), `"encoding": "draco"` and `"precision"`, then F FRAMEs, FRAME f with
        index f and source_frame f and a Draco point cloud of source frame f as its payload, then
        END `complete`. Immutable per texture version: strong `ETag: "<version>"`
        (`"<version>-exact"` for precision=exact); `Cache-Control: public, max-age=31536000,
        immutable` when `version` is given (and matches), else `no-cache`; 304 on a matching
        `If-None-Match`; Range as for frames. A weights stream's HELLO gives this URL with its
        version. 404 once the texture is deleted.
      parameters:
        - name: version
          in: query
          description: The texture version (HELLO `basis.version`). Another version than the one served is 404 `version_not_found` naming `version`.
          schema: {type: string}
        - name: precision
          in: query
          description: >-
            `stored` - the texture's own Draco frames (quantized as built, e.g. 14 bits);
            `exact` - lossless float32 Draco (no quantization), computed once per version and kept:
            weighing the terms on it reproduces the player's frames (`motex synth`, format=pc2)
            within 1e-6 of the bounding-box diagonal.
          schema: {type: string, enum: [stored, exact], default: stored}
      responses:
        "200":
          description: The basis stream
          headers:
            ETag: {schema: {type: string}, description: '"<version>" or "<version>-exact"'}
            Cache-Control: {schema: {type: string}}
            X-Motex-Version: {$ref: "#/components/headers/Version"}
          content: {application/vnd.motex.stream: {schema: {type: string, format: binary}}}
        "206": {description: "The ranges asked for (single, or multipart/byteranges)"}
        "304": {description: "If-None-Match matched the ETag"}
        "400": {$ref: "#/components/responses/BadRequest"}
        "404": {$ref: "#/components/responses/NotFound"}
        "416": {description: "No range inside the body", content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}}
  /v1/textures/{id}/heatmap.png:
    parameters: [{$ref: "#/components/parameters/TextureId"}]
    get:
      summary: Cost matrix heatmap with transitions marked (cached per version)
      responses:
        "200": {description: PNG, content: {image/png: {schema: {type: string, format: binary}}}}
        "404": {$ref: "#/components/responses/NotFound"}
  /v1/textures/{id}/frames:
    parameters: [{$ref: "#/components/parameters/TextureId"}]
    get:
      summary: N frames (stream format, or a .pc2 / .glb of the played positions)
      description: >-
        Stream format - preamble, HELLO, FRAMEs, a CURSOR every texture-fps frames, CURSOR + END with
        the final cursor. The response has a Content-Length. Range (stream and pc2, glb): one
        range gets 206 with Content-Range; several get 206 multipart/byteranges whose parts carry
        the real total; ranges are clamped to the body (bytes=0-999999 on a shorter body is the
        whole body), sorted and coalesced, so the body is produced once per request; no range
        inside the body (bytes=<len>-) is 416 with `Content-Range: bytes */<len>` and a JSON
        error; units other than bytes, malformed headers and more than --max-ranges ranges are
        ignored (200). format=pc2 is produced in bounded pieces whatever n; format=glb is built
        in memory and over --max-glb-bytes of positions is a 413 naming `n`. A texture built
        from a glTF source carries its TEXCOORD_0 and material (textures, samplers, PNG/JPEG
        images, written once) into format=glb (README "GLB from motex synth").
      parameters:
        - {$ref: "#/components/parameters/N"}
        - {$ref: "#/components/parameters/Seed"}
        - {$ref: "#/components/parameters/Cursor"}
        - {$ref: "#/components/parameters/Encoding"}
        - name: format
          in: query
          schema: {type: string, enum: [stream, pc2, glb], default: stream}
      responses:
        "200": {$ref: "#/components/responses/Stream"}
        "400": {$ref: "#/components/responses/BadRequest"}
        "404": {$ref: "#/components/responses/NotFound"}
        "206": {description: "The ranges asked for (single, or multipart/byteranges)"}
        "413": {description: "format=glb over --max-glb-bytes", content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}}
        "416": {description: "No range inside the body; header Content-Range bytes */<length>", content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}}
        "503": {$ref: "#/components/responses/Unavailable"}
  /v1/textures/{id}/stream:
    parameters: [{$ref: "#/components/parameters/TextureId"}]
    get:
      summary: Endless live stream, paced at fps (chunked)
      description: A CURSOR every fps frames. Ends with END `shutdown` (server stopping) or `texture_removed`.
      parameters:
        - {$ref: "#/components/parameters/Seed"}
        - {$ref: "#/components/parameters/Fps"}
        - {$ref: "#/components/parameters/Batch"}
        - {$ref: "#/components/parameters/Cursor"}
        - {$ref: "#/components/parameters/Encoding"}
      responses:
        "200": {$ref: "#/components/responses/Stream"}
        "400": {$ref: "#/components/responses/BadRequest"}
        "404": {$ref: "#/components/responses/NotFound"}
        "503": {$ref: "#/components/responses/Unavailable"}
  /v1/textures/{id}/streams:
    parameters: [{$ref: "#/components/parameters/TextureId"}]
    get:
      summary: Multiplexed live stream, K instances in one response (proto/STREAM.md)
      description: >-
        Instance i plays seed S + i (or a drawn seed each). Every FRAME, CURSOR and END carries its
        instance in the message header's u16 at offset 6; HELLO (once) lists the instances. Written by
        the pacers only (501 with --pacers 0); one stream slot whatever K.
      parameters:
        - {name: instances, in: query, required: true, schema: {type: integer, minimum: 1, maximum: 1024}, description: "K, up to --max-mux-instances"}
        - {$ref: "#/components/parameters/Seed"}
        - {$ref: "#/components/parameters/Fps"}
        - {$ref: "#/components/parameters/Batch"}
        - {$ref: "#/components/parameters/Encoding"}
      responses:
        "200": {$ref: "#/components/responses/Stream"}
        "400": {$ref: "#/components/responses/BadRequest"}
        "404": {$ref: "#/components/responses/NotFound"}
        "501": {description: the server runs with --pacers 0, content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}}
        "503": {$ref: "#/components/responses/Unavailable"}
    post:
      summary: Multiplexed live stream of named instances (seeds, cursors to resume, sessions)
      requestBody:
        required: true
        content:
          application/json:
            schema:
              type: object
              required: [instances]
              properties:
                instances:
                  type: array
                  minItems: 1
                  maxItems: 1024
                  items:
                    type: object
                    description: at most one of seed, cursor, session; {} draws a seed
                    properties:
                      seed: {oneOf: [{type: string, pattern: "^[0-9]+$"}, {type: integer, minimum: 0}]}
                      cursor: {type: string}
                      session: {type: string}
                    additionalProperties: false
                encoding: {type: string, enum: [draco, delta, weights]}
                fps: {type: number}
                batch: {type: integer, minimum: 1, maximum: 8}
      responses:
        "200": {$ref: "#/components/responses/Stream"}
        "400": {$ref: "#/components/responses/BadRequest"}
        "404": {$ref: "#/components/responses/NotFound"}
        "409": {description: a session instance is already streamed, content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}}
        "501": {description: the server runs with --pacers 0, content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}}
        "503": {$ref: "#/components/responses/Unavailable"}
  /v1/library/reload:
    post:
      summary: "Rescan the library directory (also on SIGHUP). Not needed between replicas: each watches the directory (--library-watch, --library-poll) and converges within about 2 s"
      security: [{bearer: []}]
      responses:
        "200":
          description: result
          content:
            application/json:
              schema:
                type: object
                properties:
                  loaded: {type: integer}
                  unchanged: {type: integer}
                  removed: {type: integer}
                  failed: {type: integer}
                  textures: {type: integer}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "403": {$ref: "#/components/responses/Forbidden"}
  /v1/jobs/{id}:
    parameters: [{name: id, in: path, required: true, schema: {type: string}}]
    get:
      summary: "A build job, on any replica: the one running it answers from memory, the others from the shared library's DIR/.jobs/ID.json (ids are j- + 96 bits from getrandom)"
      responses:
        "200": {description: job, content: {application/json: {schema: {$ref: "#/components/schemas/Job"}}}}
        "404": {$ref: "#/components/responses/NotFound"}
        "500": {description: "job_state_unreadable: the job's shared state file is not one (corrupt, not a regular file, over 64 KiB)", content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}}
  /v1/sessions:
    post:
      summary: Create a session (a server-side player)
      requestBody:
        required: true
        content:
          application/json:
            schema:
              type: object
              required: [texture]
              properties:
                texture: {type: string}
                seed: {description: "u64 as a number or a decimal string; without it a seed from getrandom (reported in the session's seed and X-Motex-Seed)", oneOf: [{type: integer}, {type: string}]}
                cursor: {type: string, description: start from a cursor instead of a seed}
      responses:
        "201": {description: "created; the id is s- + 128 bits from getrandom", headers: {X-Motex-Seed: {$ref: "#/components/headers/Seed"}}, content: {application/json: {schema: {$ref: "#/components/schemas/Session"}}}}
        "400": {$ref: "#/components/responses/BadRequest"}
        "404": {$ref: "#/components/responses/NotFound"}
        "429": {description: "this client address holds --max-sessions-per-client sessions", headers: {Retry-After: {$ref: "#/components/headers/RetryAfter"}}, content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}}
        "503": {$ref: "#/components/responses/Unavailable"}
  /v1/sessions/{sid}:
    parameters: [{$ref: "#/components/parameters/SessionId"}]
    get:
      summary: Session state
      responses:
        "200": {description: session, content: {application/json: {schema: {$ref: "#/components/schemas/Session"}}}}
        "404": {$ref: "#/components/responses/NotFound"}
    delete:
      summary: Close a session (its live stream ends with END session_closed)
      responses:
        "200": {description: closed}
        "404": {$ref: "#/components/responses/NotFound"}
  /v1/sessions/{sid}/frames:
    parameters: [{$ref: "#/components/parameters/SessionId"}]
    get:
      summary: The session's next N frames (advances it)
      parameters: [{$ref: "#/components/parameters/N"}, {$ref: "#/components/parameters/Encoding"}]
      responses:
        "200": {$ref: "#/components/responses/Stream"}
        "410": {description: "the session's texture was deleted (the session is closed; later requests get 404)", content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}}
        "400": {$ref: "#/components/responses/BadRequest"}
        "404": {$ref: "#/components/responses/NotFound"}
        "409": {description: a live stream is using the session, content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}}
  /v1/sessions/{sid}/stream:
    parameters: [{$ref: "#/components/parameters/SessionId"}]
    get:
      summary: Live stream of the session (advances it); one at a time
      parameters: [{$ref: "#/components/parameters/Fps"}, {$ref: "#/components/parameters/Batch"}, {$ref: "#/components/parameters/Encoding"}]
      responses:
        "200": {$ref: "#/components/responses/Stream"}
        "400": {$ref: "#/components/responses/BadRequest"}
        "404": {$ref: "#/components/responses/NotFound"}
        "409": {description: already streamed, content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}}
        "503": {$ref: "#/components/responses/Unavailable"}
  /v1/sessions/{sid}/transition:
    parameters: [{$ref: "#/components/parameters/SessionId"}]
    post:
      summary: Morph to a source frame as soon as possible
      requestBody:
        required: true
        content:
          application/json:
            schema: {type: object, required: [to], properties: {to: {type: integer}}}
      responses:
        "202": {description: requested, content: {application/json: {schema: {$ref: "#/components/schemas/Session"}}}}
        "400": {$ref: "#/components/responses/BadRequest"}
        "404": {$ref: "#/components/responses/NotFound"}
