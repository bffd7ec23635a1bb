"""The independent verifier: policy-induced system ⊗ Büchi automata of φ and ¬φ, invariants, certificates.

It reads policies only through :mod:`ltlrl.policy` and never imports :mod:`ltlrl.learning` (a test reads
the imports of every file here).
"""

from ltlrl.verify.certificate import (
    CERTIFICATE_SCHEMA,
    NOTIONS,
    VERDICTS,
    Certificate,
    Counterexample,
    Lasso,
    Step,
    upgrade_certificate,
)
from ltlrl.verify.check import Product, build_product, verify_policy, verify_run
from ltlrl.verify.dot import MAX_PRODUCT_NODES, certificate_to_dot
from ltlrl.verify.induced import MAX_INDUCED_STATES, Defect, InducedSystem, build_induced, check_policy_fits

__all__ = [
    "CERTIFICATE_SCHEMA",
    "MAX_INDUCED_STATES",
    "MAX_PRODUCT_NODES",
    "NOTIONS",
    "VERDICTS",
    "Certificate",
    "Counterexample",
    "Defect",
    "InducedSystem",
    "Lasso",
    "Product",
    "Step",
    "build_induced",
    "build_product",
    "certificate_to_dot",
    "check_policy_fits",
    "upgrade_certificate",
    "verify_policy",
    "verify_run",
]
