# caplan planning service. Build: docker build -t caplan .   (podman: see scripts/container-smoke.sh)
# Run:   docker run -p 8000:8000 caplan
# Read-only root filesystem: docker run --read-only --tmpfs /var/cache/caplan -p 8000:8000 caplan

# --- deps stage: a virtualenv with the pinned dependencies only (rebuilt when they change) ------
FROM python:3.11-slim AS deps

ENV PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    PIP_DEFAULT_TIMEOUT=120 \
    PYTHONDONTWRITEBYTECODE=1

RUN python -m venv /opt/venv
ENV PATH=/opt/venv/bin:$PATH

COPY requirements/docker.txt /tmp/requirements.txt
RUN pip install --no-deps -r /tmp/requirements.txt

# --- build stage: caplan itself as a wheel ----------------------------------------------------
FROM deps AS build

COPY pyproject.toml README.md /src/
COPY caplan /src/caplan
COPY plugins /src/plugins
COPY api /src/api
RUN pip wheel --no-deps --wheel-dir /wheels /src

# --- runtime stage ----------------------------------------------------------------------------
FROM python:3.11-slim

# The big dependency layer first, unchanged by code edits; then the small caplan wheel.
COPY --from=deps /opt/venv /opt/venv
COPY --from=build /wheels /tmp/wheels
RUN /opt/venv/bin/pip install --no-deps --no-index --no-cache-dir --disable-pip-version-check \
        /tmp/wheels/*.whl \
 && /opt/venv/bin/pip check --disable-pip-version-check \
 && rm -rf /tmp/wheels

# A non-root user; the numba cache is the only place the service writes (mount a tmpfs or a
# volume there when the root filesystem is read-only).
RUN useradd --system --uid 10001 --no-create-home --shell /usr/sbin/nologin caplan \
 && mkdir -p /var/cache/caplan/numba \
 && chown -R 10001:10001 /var/cache/caplan

ENV PATH=/opt/venv/bin:$PATH \
    PYTHONUNBUFFERED=1 \
    PYTHONDONTWRITEBYTECODE=1 \
    NUMBA_CACHE_DIR=/var/cache/caplan/numba \
    CAPLAN_HOST=0.0.0.0 \
    CAPLAN_PORT=8000 \
    CAPLAN_WORKERS=1

USER 10001:10001
WORKDIR /var/cache/caplan

# Compile the kernels once at build time so a container with a writable cache starts warm.
RUN python -c "import caplan; caplan.warm_up()"
EXPOSE 8000

HEALTHCHECK --interval=15s --timeout=5s --start-period=90s --retries=3 \
    CMD ["python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/healthz', timeout=4)"]

# Host, port and workers come from CAPLAN_HOST / CAPLAN_PORT / CAPLAN_WORKERS.
CMD ["caplan", "serve"]
