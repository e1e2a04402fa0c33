"""Security of the hardware link: where the server may listen, TLS, the token check and the
per-peer rate limit of failed hellos (docs/hardware-protocol.md, section 8).

Policy: on loopback anything goes (the robot is reachable from this machine only). Off
loopback the server needs a token *and* TLS (the token must not travel in clear text);
``insecure=True`` (``--insecure``) is the explicit way out and is logged and stated in every
``hello`` reply.
"""

from __future__ import annotations

import hashlib
import hmac
import ipaddress
import socket
import ssl
import threading
import time

TLS_MIN = ssl.TLSVersion.TLSv1_2


class InsecureBind(ValueError):
    """The server was asked to listen off loopback without a token or TLS."""


def is_loopback(host: str) -> bool:
    """True for ``localhost`` and loopback addresses (127.0.0.0/8, ::1)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def check_exposure(host: str, token: str | None, tls: bool, insecure: bool) -> str | None:
    """Raise :class:`InsecureBind` (one line naming the fix) for an unsafe bind.

    Returns the warning to log when ``insecure`` lets an unsafe bind through, else None.
    """
    if is_loopback(host):
        return None
    if token is None:
        problem = (f"refusing to serve the robot on {host} without a token: pass --token "
                   "(or set MADQN_ROBOT_TOKEN) and --tls-cert/--tls-key, or --insecure to let "
                   "anyone on the network move it")
        risk = "any client that reaches this port can move the robot"
    elif not tls:
        problem = (f"refusing to send the token in clear text on {host}: pass --tls-cert and "
                   "--tls-key (make cert makes a pair), or --insecure")
        risk = "the token and every command travel in clear text"
    else:
        return None
    if not insecure:
        raise InsecureBind(problem)
    return f"INSECURE (--insecure) on {host}: {risk}"


# -- TLS -----------------------------------------------------------------------------------
def server_context(cert_path: str, key_path: str) -> ssl.SSLContext:
    """TLS 1.2+ server context for a PEM certificate (chain) and its private key."""
    ctx = ssl.SSLContext(ssl.PROTOCOL_TLS_SERVER)
    ctx.minimum_version = TLS_MIN
    ctx.load_cert_chain(cert_path, key_path)
    return ctx


def normalise_fingerprint(fp: str) -> str:
    """SHA-256 fingerprint as 64 lower-case hex digits; accepts ``AB:CD:...`` as openssl
    prints it (``openssl x509 -noout -fingerprint -sha256``), with or without a prefix."""
    hexdigits = fp.split("=", 1)[-1].replace(":", "").strip().lower()
    if len(hexdigits) != 64 or any(c not in "0123456789abcdef" for c in hexdigits):
        raise ValueError(f"tls_fingerprint must be a SHA-256 fingerprint (64 hex digits, "
                         f"colons allowed), got {fp!r}")
    return hexdigits


def cert_fingerprint(der: bytes) -> str:
    """SHA-256 fingerprint (64 hex digits) of a DER certificate."""
    return hashlib.sha256(der).hexdigest()


def client_context(ca_path: str | None, fingerprint: str | None) -> ssl.SSLContext:
    """Client context: verify the chain and host name against ``ca_path`` if given; with
    only a ``fingerprint`` the chain is not checked here, the pin is (:func:`check_pin`)."""
    if ca_path is None and fingerprint is None:
        raise ValueError("TLS needs tls_ca or tls_fingerprint")
    if ca_path is not None:
        ctx = ssl.create_default_context(ssl.Purpose.SERVER_AUTH, cafile=ca_path)
    else:
        ctx = ssl.SSLContext(ssl.PROTOCOL_TLS_CLIENT)
        ctx.check_hostname = False
        ctx.verify_mode = ssl.CERT_NONE  # the pin below is the check
    ctx.minimum_version = TLS_MIN
    return ctx


def check_pin(sock: ssl.SSLSocket, fingerprint: str) -> None:
    """Raise ``ssl.SSLCertVerificationError`` unless the peer's certificate has this pin."""
    got = cert_fingerprint(sock.getpeercert(binary_form=True) or b"")
    if not hmac.compare_digest(got, normalise_fingerprint(fingerprint)):
        raise ssl.SSLCertVerificationError(
            f"certificate fingerprint sha256 {got} is not the pinned {fingerprint}")


# -- authentication ------------------------------------------------------------------------
class AuthGate:
    """The token check at ``hello`` with a token bucket of failures per peer IP.

    Each peer IP may fail ``burst`` hellos in a row; one more try comes back every
    ``refill_s`` seconds. With the bucket empty, that IP's hellos are refused
    (``rate_limited``) without looking at the token, so guessing runs at 1 / ``refill_s``
    at most. Every failure also waits ``fail_delay_s`` before its reply. A wrong and a
    missing token take the same path: the SHA-256 digests of the given and the right token
    are compared with :func:`hmac.compare_digest` (equal lengths, constant time), and the
    reply is the same.
    """

    MAX_PEERS = 4096  # full buckets are forgotten beyond this many peers

    def __init__(self, token: str, burst: int = 5, refill_s: float = 10.0,
                 fail_delay_s: float = 0.25):
        if burst < 1 or refill_s <= 0 or fail_delay_s < 0:
            raise ValueError("burst >= 1, refill_s > 0 and fail_delay_s >= 0 are required")
        self._digest = hashlib.sha256(token.encode()).digest()
        self.burst, self.refill_s, self.fail_delay_s = int(burst), float(refill_s), fail_delay_s
        self._lock = threading.Lock()
        self._buckets: dict[str, tuple[float, float]] = {}  # ip -> (tries, at monotonic s)

    def _tries(self, ip: str, now: float) -> float:
        tries, at = self._buckets.get(ip, (float(self.burst), now))
        return min(float(self.burst), tries + (now - at) / self.refill_s)

    def admit(self, ip: str, token: str | None) -> tuple[str, float]:
        """``("ok", 0)``, ``("wrong", tries left)`` after the delay, or ``("limited", retry
        after s)``."""
        ok = hmac.compare_digest(hashlib.sha256((token or "").encode()).digest(), self._digest)
        with self._lock:
            now = time.monotonic()
            tries = self._tries(ip, now)
            if tries < 1.0:
                return "limited", (1.0 - tries) * self.refill_s
            if ok:
                return "ok", 0.0
            self._buckets[ip] = (tries - 1.0, now)
            if len(self._buckets) > self.MAX_PEERS:
                self._buckets = {k: v for k, v in self._buckets.items()
                                 if self._tries(k, now) < self.burst}
        time.sleep(self.fail_delay_s)
        return "wrong", tries - 1.0


def client_handshake(context: ssl.SSLContext, sock: socket.socket, host: str, port: int,
                     tls_ca: str | None, tls_fingerprint: str | None) -> ssl.SSLSocket:
    """TLS over a client's ``sock``: chain and host name (``tls_ca``) and/or the pin
    checked; a :class:`ConnectionError` saying which failed."""
    where = f"robot server at {host}:{port}"
    tls = None
    try:
        tls = context.wrap_socket(sock, server_hostname=host if context.check_hostname else None)
        if tls_fingerprint is not None:
            check_pin(tls, tls_fingerprint)
        return tls
    except ssl.SSLCertVerificationError as exc:
        (tls or sock).close()
        trust = " and ".join(x for x in (tls_ca and f"tls_ca {tls_ca}",
                                         tls_fingerprint and "tls_fingerprint") if x)
        raise ConnectionError(f"TLS: the {where} presented a certificate that {trust} does "
                              f"not trust: {getattr(exc, 'verify_message', '') or exc}"
                              ) from None
    except (ssl.SSLError, OSError) as exc:
        sock.close()
        raise ConnectionError(f"TLS handshake with the {where} failed (does it run with "
                              f"--tls-cert?): {exc}") from None


def open_link(host: str, port: int, connect_timeout_s: float, read_timeout_s: float,
              context: ssl.SSLContext | None = None, tls_ca: str | None = None,
              tls_fingerprint: str | None = None) -> socket.socket:
    """A TCP connection to a robot server (Nagle off: one small frame a control step),
    under TLS when ``context`` is given, reading with ``read_timeout_s``; a
    :class:`ConnectionError` naming the server when it cannot be reached."""
    try:
        sock = socket.create_connection((host, port), timeout=connect_timeout_s)
    except OSError as exc:
        raise ConnectionError(f"cannot reach the robot server at {host}:{port} "
                              f"within {connect_timeout_s:g} s: {exc}") from None
    sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    if context is not None:
        sock = client_handshake(context, sock, host, port, tls_ca, tls_fingerprint)
    sock.settimeout(read_timeout_s)
    return sock
