"""TLS for the platform: the run's certificates on the server side, their checking on the client's.

A client (an agent, a supervisor) gives the platform's password only to a server whose
certificate it trusts and whose certificate names the server's address, checked against
the system's trust store plus a CA file: :class:`Trust`. ``agents server`` makes a
certificate authority for each run (:func:`write_certificates`) and writes its certificate
where the clients can be given it (``--ca FILE``); ``--insecure`` is the explicit, warned
way to skip the check.
"""

from __future__ import annotations

import datetime
import ipaddress
import ssl
import threading
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from mmagents.foundation.errors import InvalidInput
from mmagents.foundation.files import read_input

if TYPE_CHECKING:
    from cryptography import x509
    from cryptography.hazmat.primitives.asymmetric import ec

#: The largest CA file a client reads [bytes] (a bundle of every public CA is ~0.2 MB).
CA_FILE_LIMIT = 1 << 20
#: How long a run's certificates are valid [days] (a run of the server lasts less).
VALID_DAYS = 30


@dataclass(frozen=True)
class Trust:
    """How a client checks the XMPP server's certificate before it sends a password.

    Attributes:
        ca: a PEM file of CA certificates trusted besides the system's (the one
            ``agents server`` writes); None for the system's alone.
        insecure: accept any certificate, for any name (the password then goes to whoever
            answers): only when asked for, with a warning.
    """

    ca: Path | None = None
    insecure: bool = False
    #: The CA file's certificates (PEM), read once when the Trust was made.
    pem: str = ""

    @classmethod
    def of(cls, ca: str | Path | None = None, insecure: bool = False, what: str = "ca") -> Trust:
        """A checked Trust: ``ca`` is a regular file of PEM certificates, not too large.

        ``insecure`` warns (one line in the CLI) that the server's certificate goes unchecked.

        Raises:
            InvalidInput: ``ca`` is not a regular, readable file of PEM certificates of at
                most :data:`CA_FILE_LIMIT` bytes (read by
                :func:`mmagents.foundation.files.read_input`),
                or it is given with ``insecure``.
        """
        if ca is not None and insecure:
            raise InvalidInput(what, str(ca), "a CA file or insecure, not both")
        if insecure:
            warnings.warn(
                "insecure: the XMPP server's certificate is not checked; the platform's "
                "password goes to whatever server answers at that address",
                stacklevel=2,
            )
            return cls(insecure=True)
        if ca is None:
            return cls()
        trust = cls(ca=Path(ca), pem=_read_ca(Path(ca), what))
        trust.context(what)  # a file OpenSSL cannot read is refused now, not at the login
        return trust

    def context(self, what: str = "ca") -> ssl.SSLContext:
        """An SSL context for a client: the server's certificate and name checked.

        One per Trust, shared by its connections (making one, the system's store loaded,
        takes ~70 ms: a solve's eight logins paid it eight times).

        Raises:
            InvalidInput: the CA file holds no certificate OpenSSL can read.
        """
        with _CONTEXTS_LOCK:
            context = _CONTEXTS.get(self)
            if context is None:
                context = _CONTEXTS[self] = self._context(what)
            return context

    def _context(self, what: str) -> ssl.SSLContext:
        context = ssl.create_default_context(ssl.Purpose.SERVER_AUTH)
        if self.insecure:
            context.check_hostname = False
            context.verify_mode = ssl.CERT_NONE
            return context
        if self.ca is not None:
            try:
                context.load_verify_locations(cadata=self.pem)
            except (ssl.SSLError, ValueError) as exc:
                raise InvalidInput(
                    what, str(self.ca), f"a PEM file of CA certificates ({_reason(exc)})"
                ) from None
        return context


#: Each Trust's SSL context, made once (a context is safe to share between connections).
_CONTEXTS: dict[Trust, ssl.SSLContext] = {}
_CONTEXTS_LOCK = threading.Lock()


def _read_ca(path: Path, what: str) -> str:
    """The text of a CA file: a regular file of at most :data:`CA_FILE_LIMIT` bytes."""
    text = read_input(path, what, CA_FILE_LIMIT, kind="PEM")
    if "-----BEGIN CERTIFICATE-----" not in text:
        raise InvalidInput(what, str(path), "a PEM file of CA certificates (none in it)")
    return text


def _reason(exc: BaseException) -> str:
    if isinstance(exc, ssl.SSLError) and exc.reason:
        return str(exc.reason).lower().replace("_", " ")
    return getattr(exc, "strerror", None) or str(exc) or type(exc).__name__


def untrusted_reason(error: BaseException) -> str:
    """Why a TLS handshake refused the server's certificate, in a few words."""
    if isinstance(error, ssl.SSLCertVerificationError) and error.verify_message:
        return error.verify_message.rstrip(".")
    return _reason(error)


#: The files a run's certificates are written to, in its certificate folder.
CA_CERTIFICATE = "ca.crt"


def write_certificates(folder: Path, host: str, key_file: str, certificate_file: str) -> Path:
    """A certificate authority for one run, and the server's key and certificate it signs.

    The server's certificate names ``host`` (an IP address as one, a DNS name as one), so a
    client checks both the chain and the name. The authority's key is not kept.

    Args:
        folder: the run's certificate folder (made, private, if missing).
        host: the address the clients connect to: the XMPP domain.
        key_file: the server's key's file name in ``folder``.
        certificate_file: the server's certificate's file name in ``folder``.

    Returns:
        The authority's certificate (``folder/ca.crt``): what clients are given as ``--ca``.
    """
    from cryptography.hazmat.primitives import serialization

    folder.mkdir(mode=0o700, exist_ok=True)
    now = datetime.datetime.now(datetime.UTC)
    start, end = now - datetime.timedelta(minutes=5), now + datetime.timedelta(days=VALID_DAYS)
    authority_key, authority_certificate = _authority(host, start, end)
    key, certificate = _server_certificate(host, authority_key, authority_certificate, start, end)
    private = folder / key_file
    private.touch(mode=0o600)
    private.write_bytes(
        key.private_bytes(
            serialization.Encoding.PEM,
            serialization.PrivateFormat.TraditionalOpenSSL,
            serialization.NoEncryption(),
        )
    )
    (folder / certificate_file).write_bytes(certificate.public_bytes(serialization.Encoding.PEM))
    ca = folder / CA_CERTIFICATE
    ca.write_bytes(authority_certificate.public_bytes(serialization.Encoding.PEM))
    return ca


def _authority(
    host: str, start: datetime.datetime, end: datetime.datetime
) -> tuple[ec.EllipticCurvePrivateKey, x509.Certificate]:
    """A run's certificate authority: its key, and its self-signed certificate (for ``host``)."""
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes
    from cryptography.hazmat.primitives.asymmetric import ec
    from cryptography.x509.oid import NameOID

    authority_key = ec.generate_private_key(ec.SECP256R1())
    authority = x509.Name(
        [x509.NameAttribute(NameOID.COMMON_NAME, f"mmagents XMPP run CA for {host}")]
    )
    authority_certificate = (
        x509.CertificateBuilder()
        .subject_name(authority)
        .issuer_name(authority)
        .public_key(authority_key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(start)
        .not_valid_after(end)
        .add_extension(x509.BasicConstraints(ca=True, path_length=0), critical=True)
        .add_extension(_usage(signs=True), critical=True)
        .add_extension(
            x509.SubjectKeyIdentifier.from_public_key(authority_key.public_key()), critical=False
        )
        .sign(authority_key, hashes.SHA256())
    )
    return authority_key, authority_certificate


def _server_certificate(
    host: str,
    authority_key: ec.EllipticCurvePrivateKey,
    authority_certificate: x509.Certificate,
    start: datetime.datetime,
    end: datetime.datetime,
) -> tuple[ec.EllipticCurvePrivateKey, x509.Certificate]:
    """The server's key, and its certificate for ``host`` signed by the authority."""
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes
    from cryptography.hazmat.primitives.asymmetric import ec
    from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID

    key = ec.generate_private_key(ec.SECP256R1())
    try:
        name: x509.GeneralName = x509.IPAddress(ipaddress.ip_address(host))
    except ValueError:
        name = x509.DNSName(host)
    certificate = (
        x509.CertificateBuilder()
        .subject_name(x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, host)]))
        .issuer_name(authority_certificate.subject)
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(start)
        .not_valid_after(end)
        .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
        .add_extension(_usage(signs=False), critical=True)
        .add_extension(x509.ExtendedKeyUsage([ExtendedKeyUsageOID.SERVER_AUTH]), critical=False)
        .add_extension(x509.SubjectAlternativeName([name]), critical=False)
        .add_extension(
            x509.AuthorityKeyIdentifier.from_issuer_public_key(authority_key.public_key()),
            critical=False,
        )
        .sign(authority_key, hashes.SHA256())
    )
    return key, certificate


def _usage(signs: bool) -> x509.KeyUsage:
    from cryptography import x509

    return x509.KeyUsage(
        digital_signature=not signs,
        content_commitment=False,
        key_encipherment=False,
        data_encipherment=False,
        key_agreement=False,
        key_cert_sign=signs,
        crl_sign=signs,
        encipher_only=False,
        decipher_only=False,
    )


__all__ = ["CA_FILE_LIMIT", "Trust", "untrusted_reason", "write_certificates"]
