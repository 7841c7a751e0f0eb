"""Request dependencies: settings, the store, the job runner, the dataset cache, the token."""

from __future__ import annotations

import hmac
from collections import OrderedDict
from threading import Lock
from typing import Annotated

from fastapi import Depends, HTTPException, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer

from app.physics import Spectrum
from app.store import Store

from .settings import Settings, get_settings

__all__ = [
    "SettingsDep",
    "SpectrumCache",
    "StoreDep",
    "authorize",
    "get_store",
    "load_spectrum",
]

_WRITES = {"POST", "PUT", "PATCH", "DELETE"}
_OPEN = {"/api/health"}
_BEARER = HTTPBearer(auto_error=False, description="GLOVELAB_API_TOKEN, when the server sets one")


def get_store(request: Request) -> Store:
    """Return the application's store."""
    return request.app.state.store


SettingsDep = Annotated[Settings, Depends(get_settings)]
StoreDep = Annotated[Store, Depends(get_store)]


def authorize(
    request: Request,
    settings: SettingsDep,
    credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(_BEARER)],
) -> None:
    """Refuse (401) API writes, and reads when protected, without the configured bearer token."""
    token = settings.api_token
    path = request.url.path
    if not token or not path.startswith("/api/") or path in _OPEN:
        return
    if request.method not in _WRITES and not settings.protect_reads:
        return
    given = credentials.credentials if credentials else ""
    if not hmac.compare_digest(given.encode(), token.encode()):
        reason = "missing" if credentials is None else "wrong"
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
