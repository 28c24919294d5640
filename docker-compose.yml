# cohand with PostgreSQL: `COHAND_DB_PASSWORD=... docker compose up`.
# There is no default password: compose refuses to start without COHAND_DB_PASSWORD.
# Create the first experimenter with
#   docker compose exec app cohand user add NAME
services:
  db:
    image: postgres:16
    environment:
      POSTGRES_DB: cohand
      POSTGRES_USER: cohand
      POSTGRES_PASSWORD: ${COHAND_DB_PASSWORD:?set COHAND_DB_PASSWORD}
    volumes:
      - cohand-db:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U cohand -d cohand"]
      interval: 5s
      timeout: 5s
      retries: 12
    restart: unless-stopped

  app:
    build:
      context: .
      dockerfile: Dockerfile
    command: ["cohand", "serve", "--host", "0.0.0.0", "--port", "8000", "--viewer-port", "8080"]
    environment:
      COHAND_DATABASE_URL: postgresql+psycopg://cohand:${COHAND_DB_PASSWORD:?set COHAND_DB_PASSWORD}@db:5432/cohand
    ports:
      - "127.0.0.1:8000:8000"
      - "127.0.0.1:8080:8080"
    depends_on:
      db:
        condition: service_healthy
    restart: unless-stopped

volumes:
  cohand-db:
