"""How the tests in tests/mpi start a real mpirun: as root in CI containers,
oversubscribed on a small machine."""
import os

MPIRUN = os.environ.get("MPIRUN", "mpirun")


def mpi_env(extra=None):
    env = dict(os.environ)
    # Root in CI containers; shared memory between the ranks only (no
    # network probing); no CMA (containers often forbid ptrace).
    env.update({
        "OMPI_ALLOW_RUN_AS_ROOT": "1",
        "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
        "OMPI_MCA_btl": "self,vader",
        "OMPI_MCA_btl_vader_single_copy_mechanism": "none",
        "OMPI_MCA_rmaps_base_oversubscribe": "1",
        "OMPI_MCA_hwloc_base_binding_policy": "none",
    })
    env.update(extra or {})
    return env


def launch(ranks, cmd):
    """`cmd` on `ranks` ranks (1: alone, without mpirun)."""
    return ([MPIRUN, "--oversubscribe", "-np", str(ranks)] if ranks > 1 else []) + list(cmd)
