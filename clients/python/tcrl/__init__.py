"""tcrl: the Python driver of tcrl-server, the online TC-DQN/DQN/TC-DDPG/DDPG agent server.

    import tcrl
    with tcrl.Client("tcp://127.0.0.1:5555") as client:
        with client.create_session(algo="tc-dqn", obs_dim=4, action={"n": 2}, seed=1) as session:
            result = tcrl.train(session, env, steps=50_000)

Every server error raises a subclass of tcrl.TcrlError whose ``code`` is the protocol's
error code; tcrl.Timeout is raised when no reply comes. The wire protocol is
proto/PROTOCOL.md in the tcrl repository.
"""
from .client import Client
from .connection import Connection
from .errors import (ActorWarning, BadField, BadMessage, BadReply, BadVersion, InputWarning, InternalError, LimitExceeded, Refused,
                     RestartWarning, TcrlError, Timeout, Unauthorized, Unavailable, UnknownOp, UnknownSession)
from .policy import Policy
from .residual import Residual
from .run_loop import RunResult, evaluate, train, validate
from .session import Session, StepReply
from ._version import VERSION as __version__

__all__ = ["Client", "Connection", "Session", "StepReply", "Policy", "Residual", "RunResult", "train", "evaluate", "validate", "TcrlError",
           "BadMessage", "BadVersion", "UnknownOp", "BadField", "UnknownSession", "LimitExceeded", "Unavailable",
           "Unauthorized", "InternalError", "BadReply", "Timeout", "Refused", "InputWarning", "ActorWarning", "RestartWarning"]
