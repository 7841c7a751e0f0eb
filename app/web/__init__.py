"""The FastAPI web layer: REST API, page, figure builders."""
