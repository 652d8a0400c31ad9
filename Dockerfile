# One image for the API and the workers of uav-route-planner.
#   API (default):  uavplan serve --host 0.0.0.0 --port 8000
#   worker:         uavplan worker
# Configured by environment variables (REDIS_URL, UAVPLAN_API_KEYS, ...): see the README's
# "Configuration" table.
#
#   docker build -t uav-route-planner .
#   docker build --network host --build-arg PYTHON_IMAGE=local/python:3.11-bookworm -t uav-route-planner .
#
# Two stages. `wheel` lists the dependencies named in pyproject.toml (the runtime ones and
# the service and worker extras) and builds the project's wheel from the sources (the
# build context is only what .dockerignore lets through; no build/ or *.egg-info of a
# checkout reaches it). The final stage installs those dependencies, and nothing of the
# project, into a virtual environment in one layer, rebuilt only when the list changes;
# then the wheel and the example missions on top. Few steps, and the metadata first, on
# purpose: with the `vfs` storage driver every step copies the whole image so far.
ARG PYTHON_IMAGE=python:3.11-slim

FROM ${PYTHON_IMAGE} AS wheel
COPY pyproject.toml /src/pyproject.toml
RUN python3 -c "import tomllib; p = tomllib.load(open('/src/pyproject.toml', 'rb'))['project']; \
extra = p['optional-dependencies']; \
print('\n'.join(sorted(set(p['dependencies'] + extra['service'] + extra['worker']))))" \
    > /requirements.txt
COPY . /src
RUN python3 -m pip wheel --no-cache-dir --no-deps --wheel-dir /dist /src \
    && cp -r /src/examples /dist/examples

FROM ${PYTHON_IMAGE}
ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    VIRTUAL_ENV=/opt/uavplan \
    PATH=/opt/uavplan/bin:$PATH \
    NUMBA_CACHE_DIR=/opt/uavplan/numba-cache \
    MPLCONFIGDIR=/tmp/matplotlib \
    UAVPLAN_DEM_DIR=/data/dems \
    UAVPLAN_EXAMPLES_DIR=/opt/uavplan/share/examples
# The image's metadata comes first, while the image is small (see above). No HEALTHCHECK:
# the same image runs workers, which serve no HTTP; the compose file gives the API its
# own. The DEM folder is a volume in the compose file, not here (a VOLUME line would
# drop what later steps put there).
EXPOSE 8000
CMD ["uavplan", "serve", "--host", "0.0.0.0", "--port", "8000"]
COPY --from=wheel /requirements.txt /tmp/requirements.txt
# PROJ's EGM96 geoid grid (proj-data: egm96_15.gtx in /usr/share/proj): the plan's heights
# above the WGS 84 ellipsoid and DEMs on other vertical datums need it (planner_core.model.geoid).
RUN apt-get update \
    && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends proj-data \
    && rm -rf /var/lib/apt/lists/* \
    && python3 -m venv /opt/uavplan \
    && pip install -r /tmp/requirements.txt \
    && rm /tmp/requirements.txt \
    && useradd --uid 10001 --create-home --home-dir /home/uavplan --shell /usr/sbin/nologin uavplan \
    && mkdir -p /data/dems \
    && chown uavplan:uavplan /data/dems
COPY --from=wheel /dist/ /tmp/dist/
# `uavplan compile` fills numba's cache with every kernel the warm-up, the bench and the
# examples use. The image has no C compiler, so it builds no ahead-of-time module (it says
# so): the workers load the kernels once from the cache and fork jobs from there.
RUN pip install --no-deps /tmp/dist/*.whl \
    && mkdir -p /opt/uavplan/share \
    && mv /tmp/dist/examples /opt/uavplan/share/examples \
    && python -c "import planner_core, service.app, worker.cli; print('uav-route-planner', planner_core.__version__)" \
    && mkdir -p /opt/uavplan/numba-cache \
    && NUMBA_CACHE_DIR=/opt/uavplan/numba-cache uavplan compile /opt/uavplan/share/examples/*.json \
    && chown -R uavplan:uavplan /opt/uavplan/numba-cache \
    && rm -rf /tmp/dist /tmp/matplotlib /tmp/numba-cache

USER uavplan
