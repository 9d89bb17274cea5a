"""CurveZMQ keys from ZeroMQ certificate files (what tcrl-keygen and
zmq.auth.create_certificates write: NAME.key public, NAME.key_secret secret)."""
import os

import zmq.auth


class CurveKeys:
    """What a CURVE client needs: the server's public key and this client's key pair (Z85 bytes)."""

    def __init__(self, server_public, client_public, client_secret):
        self.server_public = server_public
        self.client_public = client_public
        self.client_secret = client_secret

    def apply(self, socket):
        """Makes ``socket`` a CURVE client of the server; call before it connects."""
        socket.curve_serverkey = self.server_public
        socket.curve_publickey = self.client_public
        socket.curve_secretkey = self.client_secret


def _load(path, what):
    try:
        public, secret = zmq.auth.load_certificate(os.fspath(path))
    except (OSError, ValueError) as e:
        raise ValueError(f"{what} {path!s} is not a readable ZeroMQ certificate: {e}") from e
    for name, key in (("public-key", public), ("secret-key", secret)):
        if key is not None and len(key) != 40:
            raise ValueError(f"{what} {path!s}: its {name} is not a CURVE key (40 characters of Z85)")
    return public, secret


def load_curve_keys(server_key, client_key):
    """Reads the server's public certificate (its NAME.key) and this client's secret one
    (NAME.key_secret). Returns None when both are None; raises ValueError when only one is
    given or a file is not a certificate of the right kind."""
    if server_key is None and client_key is None:
        return None
    if server_key is None or client_key is None:
        raise ValueError("server_key and client_key go together: the server's NAME.key and this client's "
                         "NAME.key_secret (tcrl-keygen makes the pairs)")
    server_public, _ = _load(server_key, "server_key")
    client_public, client_secret = _load(client_key, "client_key")
    if client_secret is None:
        raise ValueError(f"client_key {client_key!s} holds no secret-key: give this client's NAME.key_secret, "
                         "not its NAME.key")
    return CurveKeys(server_public, client_public, client_secret)
