# GloveLab lab-server image: `docker build -t glovelab .`
# `docker run -d -p 8000:8000 -v glovelab-data:/data -e GLOVELAB_API_TOKEN=... glovelab`

# --- build stage: turn the source tree into a wheel carrying static/, templates/ and data/ ---
FROM python:3.11-slim AS build
ENV PIP_NO_CACHE_DIR=1 PIP_DISABLE_PIP_VERSION_CHECK=1
RUN pip install "setuptools>=70.1"
WORKDIR /src
COPY . .
RUN pip wheel . --no-deps --no-build-isolation --wheel-dir /dist

# --- runtime stage ---
FROM python:3.11-slim
ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1

# Dependency layer: depends on pyproject.toml only, so code changes reuse it from the cache.
COPY pyproject.toml /tmp/pyproject.toml
RUN python -c "import tomllib; p = tomllib.load(open('/tmp/pyproject.toml', 'rb'))['project']; \
print('\n'.join(p['dependencies'] + p['optional-dependencies']['postgres']))" \
        > /tmp/requirements.txt \
    && pip install -r /tmp/requirements.txt \
    && rm /tmp/pyproject.toml /tmp/requirements.txt

# The application itself, installed as the wheel built above (not editable, no source tree).
COPY --from=build /dist/ /tmp/dist/
RUN pip install --no-deps /tmp/dist/glovelab-*.whl && rm -rf /tmp/dist

RUN groupadd --system --gid 10001 glovelab \
    && useradd --system --uid 10001 --gid glovelab --home-dir /data --no-create-home \
        --shell /usr/sbin/nologin glovelab \
    && mkdir -p /data && chown glovelab:glovelab /data

# Configuration by environment. Unset GLOVELAB_DATABASE_URL means the SQLite file in /data;
# set it to e.g. postgresql+psycopg://user:password@host:5432/glovelab for PostgreSQL.
# Set GLOVELAB_API_TOKEN (docker run -e) to require `Authorization: Bearer <token>` on writes.
# GLOVELAB_SHUTDOWN_GRACE_S fits docker stop's default 10 s: running jobs get 8 s to finish and
# are marked failed after that (raise it together with `docker run --stop-timeout`).
ENV GLOVELAB_DATA_DIR=/data \
    GLOVELAB_WORKERS=2 \
    GLOVELAB_MAX_UPLOAD_BYTES=20971520 \
    GLOVELAB_LOG_LEVEL=info \
    GLOVELAB_SHUTDOWN_GRACE_S=8

VOLUME /data
WORKDIR /data
USER 10001:10001
EXPOSE 8000

HEALTHCHECK --interval=30s --timeout=5s --start-period=20s --retries=3 \
    CMD ["python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/api/health', timeout=4)"]

# exec: glovelab (uvicorn) is PID 1 and receives docker stop's SIGTERM for a graceful shutdown.
CMD ["sh", "-c", "exec glovelab serve --host 0.0.0.0 --port 8000 --workers \"${GLOVELAB_WORKERS}\""]
