"""Peers: adapters of other optimization libraries, registered when their extra is installed.

    pip install "hybrid-qarl[peers]"

==============  =================================================  ========================
name            what                                               needs
==============  =================================================  ========================
optuna_tpe      Optuna's TPESampler                                optuna
optuna_cmaes    Optuna's CmaEsSampler                              optuna, cmaes
nevergrad       a Nevergrad optimizer (option ``optimizer``)       nevergrad
==============  =================================================  ========================

Each is a ``hybrid.adapters.HandleOptimizer``: seeded from the optimizer's seed, told
``hybrid.scores.rank_score`` of each outcome (every success above every failure), its state JSON
data restored by replay. The modules are imported on first use (``hybrid.make(name, ...)``), so
``import hybrid`` stays fast; without the library, ``hybrid.available()`` does not list the name
and ``hybrid.make`` says what to install. Optuna's GPSampler needs PyTorch and is not shipped.
"""

from __future__ import annotations

from ..registry import register_lazy

INSTALL = 'pip install "hybrid-qarl[peers]"'

PEERS = {
    "optuna_tpe": ("hybrid.peers.optuna_peer", ("optuna",)),
    "optuna_cmaes": ("hybrid.peers.optuna_peer", ("optuna", "cmaes")),
    "nevergrad": ("hybrid.peers.nevergrad_peer", ("nevergrad",)),
}

for _name, (_module, _requires) in PEERS.items():
    register_lazy(_name, _module, _requires, INSTALL)


def installed() -> list[str]:
    """The peers whose libraries are installed, in the table's order."""
    from ..registry import installed_lazy

    ready = set(installed_lazy())
    return [name for name in PEERS if name in ready]
