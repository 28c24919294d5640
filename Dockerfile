# cohand's lab console: this package installed from source, served by `cohand serve`.
# Build and run with docker-compose.yml (PostgreSQL beside it); the database URL, with its
# password, comes from the environment at run time, never from the image.
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1

# Only what the package is built from (no virtualenv, database or git history).
WORKDIR /src
COPY pyproject.toml README.md ./
COPY cohand ./cohand
COPY experiment ./experiment
COPY server ./server
COPY migrations ./migrations
RUN pip install . && rm -rf /src

RUN useradd --create-home --uid 10001 cohand
USER cohand
WORKDIR /home/cohand

EXPOSE 8000 8080
CMD ["cohand", "serve", "--host", "0.0.0.0", "--port", "8000"]
