"""Request dependencies: settings, the store, the job runner, the dataset cache, the token."""

from __future__ import annotations

import hmac
from collections import OrderedDict
from threading import Lock
from typing import Annotated

from fastapi import Depends, HTTPException, Request

from app.physics import Spectrum
from app.store import Store

from .settings import Settings, get_settings

__all__ = [
    "OPEN_PATHS",
    "WRITES",
    "SettingsDep",
    "SpectrumCache",
    "StoreDep",
    "authorize",
    "needs_token",
    "get_store",
    "load_spectrum",
]

WRITES = frozenset({"POST", "PUT", "PATCH", "DELETE"})
#: API paths open without a token even when reads are protected (the container health check).
OPEN_PATHS = frozenset({"/api/health"})


async def get_store(request: Request) -> Store:
    """Return the application's store (async: trivial work stays on the event loop)."""
    return request.app.state.store


SettingsDep = Annotated[Settings, Depends(get_settings)]
StoreDep = Annotated[Store, Depends(get_store)]


def needs_token(method: str, path: str, settings: Settings) -> bool:
    """Return True when a request of `method` on `path` must carry the API token."""
    if not settings.api_token or not path.startswith("/api/") or path in OPEN_PATHS:
        return False
    return method in WRITES or settings.protect_reads


async def authorize(request: Request, settings: SettingsDep) -> None:
    """Refuse (401) API writes, and reads when protected, without the configured bearer token.

    Async because it never blocks: a sync dependency would cost a thread-pool hop per request.
    """
    if not needs_token(request.method, request.url.path, settings):
        return
    scheme, _, given = request.headers.get("authorization", "").partition(" ")
    if scheme.lower() != "bearer" or not given:
        reason = "missing"
    elif hmac.compare_digest(given.strip().encode(), settings.api_token.encode()):
        return
    else:
        reason = "wrong"
    raise HTTPException(
        401,
        f"{reason} API token: send 'Authorization: Bearer <GLOVELAB_API_TOKEN>'",
        headers={"WWW-Authenticate": "Bearer"},
    )


class SpectrumCache:
    """A thread-safe LRU cache of parsed datasets by id (datasets never change once stored)."""

    def __init__(self, size: int = 256):
        self._size = size
        self._items: OrderedDict[str, Spectrum] = OrderedDict()
        self._lock = Lock()

    def get(self, key: str) -> Spectrum | None:
        """Return the cached spectrum, or None."""
        with self._lock:
            value = self._items.get(key)
            if value is not None:
                self._items.move_to_end(key)
            return value

    def put(self, key: str, value: Spectrum) -> None:
        """Cache a spectrum, evicting the least recently used one when full."""
        with self._lock:
            self._items[key] = value
            self._items.move_to_end(key)
            while len(self._items) > self._size:
                self._items.popitem(last=False)

    def discard(self, key: str) -> None:
        """Forget one id."""
        with self._lock:
            self._items.pop(key, None)


def load_spectrum(request: Request, dataset_id: str, field: str, quantity: str | None = None):
    """Return a stored dataset's spectrum (cached), or raise 404/422 naming `field`.

    A cache hit still checks the dataset exists, so a deletion by another worker is seen.
    """
    store: Store = request.app.state.store
    cache: SpectrumCache = request.app.state.spectra
    spectrum = cache.get(dataset_id)
    if spectrum is not None and not store.has_dataset(dataset_id):
        cache.discard(dataset_id)
        spectrum = None
    if spectrum is None:
        record = store.get_dataset(dataset_id)
        if record is None:
            raise HTTPException(404, f"{field}: no dataset with id {dataset_id!r}")
        spectrum = record.spectrum
        cache.put(dataset_id, spectrum)
    if quantity is not None and spectrum.quantity != quantity:
        raise HTTPException(
            422,
            f"{field}: dataset {dataset_id!r} holds {spectrum.quantity}, expected {quantity}",
        )
    return spectrum
