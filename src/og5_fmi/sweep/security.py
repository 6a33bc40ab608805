"""Who the sweep trusts: the Dask scheduler's address, with TLS when it is remote.

Dask exchanges pickled data: the scheduler (and whoever can reach a ``tcp://`` scheduler)
can run arbitrary code in the ``og5`` process and in every worker. A plain ``tcp://``
address is therefore for a cluster on a network you control; anywhere else use
``tls://`` with a CA that signs the scheduler's and the workers' certificates and a client
certificate for ``og5`` (:func:`dask_security` builds the
:class:`distributed.security.Security`; ``og5 sweep --tls-ca-file --tls-cert --tls-key``).
"""

from __future__ import annotations

import os
from pathlib import Path

from og5_fmi.schema import check_file
from og5_fmi.sweep.config import SweepError

__all__ = ["PLAIN_SCHEDULER_WARNING", "check_address", "dask_security"]

#: Printed by ``og5 sweep`` for a scheduler address without TLS.
PLAIN_SCHEDULER_WARNING = (
    "og5: warning: the Dask scheduler {address} is not authenticated or encrypted; whoever "
    "controls it can run code in this process (use a tls:// address with --tls-ca-file, "
    "--tls-cert and --tls-key outside a network you control)")


def check_address(address: str) -> str:
    """``address`` if it is a Dask scheduler address (``tcp://host:port``, ``tls://host:port``,
    ``host:port`` or another scheme of ``distributed`` but ``inproc``), else
    :class:`SweepError` naming ``--scheduler``: checked before any warning, file or
    connection."""
    from distributed.comm.addressing import parse_address, parse_host_port
    from distributed.comm.registry import backends

    why = None
    try:
        scheme, loc = parse_address(address if "://" in address else f"tcp://{address}")
        if scheme not in set(backends) - {"inproc"}:
            why = f"unknown scheme {scheme}://"
        else:
            port = parse_host_port(loc)[1]  # host and port required
            if not 0 < int(port) < 65536:
                why = f"port {port} is not in 1..65535"
    except (ValueError, TypeError) as exc:
        why = " ".join(str(exc).split())
    if why is not None:
        raise SweepError(f"--scheduler {address!r} is not a Dask scheduler address ({why}); "
                         "expected tcp://HOST:PORT or tls://HOST:PORT")
    return address


def _tls_file(value: str | os.PathLike | None, option: str) -> str | None:
    if value is None:
        return None
    # Missing, a folder, a device or pipe: each said as what it is (check_file).
    return str(check_file(Path(value), option, SweepError))


def dask_security(scheduler: str | None, ca_file: str | os.PathLike | None = None,
                  cert: str | os.PathLike | None = None,
                  key: str | os.PathLike | None = None):
    """The :class:`distributed.security.Security` for ``scheduler``, or None (no TLS).

    Parameters
    ----------
    scheduler : str or None
        The scheduler address; ``tls://...`` needs ``ca_file`` and ``cert``.
    ca_file : path, optional
        PEM file of the certificate authority the scheduler's certificate must chain to.
    cert : path, optional
        PEM file of og5's client certificate (and its key, unless ``key`` is given).
    key : path, optional
        PEM file of the client certificate's private key.

    Raises
    ------
    SweepError
        ``scheduler`` is not an address (:func:`check_address`), TLS files without a
        ``tls://`` scheduler, a ``tls://`` scheduler without them, or a file that does not
        exist (before any connection is made).
    """
    if scheduler is not None:
        check_address(scheduler)
    given = [n for n, v in (("--tls-ca-file", ca_file), ("--tls-cert", cert),
                            ("--tls-key", key)) if v is not None]
    tls = scheduler is not None and scheduler.startswith("tls://")
    if not tls:
        if given:
            raise SweepError(f"{given[0]} needs a tls:// scheduler address (--scheduler "
                             f"{scheduler or 'not given'})")
        return None
    if ca_file is None or cert is None:
        raise SweepError(f"the tls:// scheduler {scheduler} needs --tls-ca-file and "
                         "--tls-cert (and --tls-key unless the key is in the certificate "
                         "file)")
    from distributed.security import Security

    return Security(tls_ca_file=_tls_file(ca_file, "--tls-ca-file"),
                    tls_client_cert=_tls_file(cert, "--tls-cert"),
                    tls_client_key=_tls_file(key, "--tls-key"), require_encryption=True)
