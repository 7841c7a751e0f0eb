"""API routers: every module here defines ``router`` and is included by the app factory."""
