"""The Dask scheduler is trusted with code execution: a tls:// scheduler with certificates
(a real local TLS cluster with certificates generated here), clear errors before any
connection otherwise, and a warning for an unencrypted one."""

import shutil
import subprocess

import pytest

from og5_fmi.cli import main
from og5_fmi.sweep import SweepConfig, SweepError, dask_security, run_sweep


def _certs(folder):
    """A CA and one certificate it signs (for the scheduler, worker and client alike)."""
    if shutil.which("openssl") is None:
        pytest.skip("openssl not installed")

    def ssl(*args):
        subprocess.run(["openssl", *args], check=True, capture_output=True, cwd=folder,
                       timeout=60)

    ssl("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", "ca.key", "-out",
        "ca.pem", "-days", "2", "-subj", "/CN=og5-test-ca")
    ssl("req", "-newkey", "rsa:2048", "-nodes", "-keyout", "node.key", "-out", "node.csr",
        "-subj", "/CN=localhost")
    (folder / "ext.cnf").write_text("subjectAltName=DNS:localhost,IP:127.0.0.1\n")
    ssl("x509", "-req", "-in", "node.csr", "-CA", "ca.pem", "-CAkey", "ca.key",
        "-CAcreateserial", "-out", "node.pem", "-days", "2", "-extfile", "ext.cnf")
    return folder / "ca.pem", folder / "node.pem", folder / "node.key"


def test_sweep_on_a_tls_cluster(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    from distributed.security import Security

    ca, cert, key = _certs(tmp_path)
    server = Security(tls_ca_file=str(ca), tls_scheduler_cert=str(cert),
                      tls_scheduler_key=str(key), tls_worker_cert=str(cert),
                      tls_worker_key=str(key), tls_client_cert=str(cert),
                      tls_client_key=str(key), require_encryption=True)
    cfg = SweepConfig(case="traj2-gamma45", n_samples=60, x=(0.0,), y=(0.0, 0.05), z=(0.0,))
    with distributed.LocalCluster(n_workers=1, processes=False, threads_per_worker=1,
                                  protocol="tls://", security=server,
                                  dashboard_address=":0", host="127.0.0.1") as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tls://")
        sec = dask_security(address, ca, cert, key)
        assert sec.require_encryption and sec.tls_client_cert == str(cert)
        run = run_sweep(cfg, tmp_path / "s.sqlite", scheduler=address, security=sec,
                        progress=False)
        assert run.n_new == cfg.n_points == 2
        plain = address.replace("tls://", "tcp://")
        with pytest.raises((OSError, TimeoutError)):  # no plain-text way in
            distributed.Client(plain, timeout="3s")


def test_tls_options_are_checked_before_any_connection(tmp_path, capsys):
    pem = tmp_path / "x.pem"
    pem.write_text("not used")
    cases = [
        (["--scheduler", "tls://127.0.0.1:1"], "needs --tls-ca-file and --tls-cert"),
        (["--scheduler", "tls://127.0.0.1:1", "--tls-ca-file", str(pem)], "needs --tls"),
        (["--scheduler", "tcp://127.0.0.1:1", "--tls-cert", str(pem)], "needs a tls://"),
        (["--tls-ca-file", str(pem)], "needs a tls://"),
        (["--scheduler", "tls://127.0.0.1:1", "--tls-ca-file", str(tmp_path / "no.pem"),
          "--tls-cert", str(pem)], "--tls-ca-file"),
    ]
    for extra, msg in cases:
        rc = main(["sweep", "--config", str(tmp_path / "missing.toml"), "--out",
                   str(tmp_path / "o"), *extra])
        err = capsys.readouterr().err
        assert rc == 2 and err.count("\n") == 1 and msg in err, err
    assert dask_security(None) is None and dask_security("tcp://h:1") is None
    with pytest.raises(SweepError, match="--tls-ca-file not found"):
        dask_security("tls://h:1", tmp_path / "no.pem", pem)
    with pytest.raises(SweepError, match="--tls-ca-file .* is a folder, not a file"):
        dask_security("tls://h:1", tmp_path, pem)
    with pytest.raises(SweepError, match="--tls-cert .* is a folder, not a file"):
        dask_security("tls://h:1", pem, tmp_path)


def test_unencrypted_scheduler_is_warned_about(tmp_path, capsys, monkeypatch):
    import og5_fmi.sweep as sweep

    def stop(*a, **k):
        raise SweepError("stopped before connecting")

    cfg = tmp_path / "w.toml"
    cfg.write_text('[trajectory]\ncase = "traj1-phi90"\n')
    monkeypatch.setattr(sweep, "run_sweep", stop)
    assert main(["sweep", "--config", str(cfg), "--out", str(tmp_path / "o"),
                 "--scheduler", "tcp://127.0.0.1:1"]) == 2
    err = capsys.readouterr().err
    assert "warning: the Dask scheduler tcp://127.0.0.1:1 is not authenticated" in err
    assert "can run code in this process" in err
