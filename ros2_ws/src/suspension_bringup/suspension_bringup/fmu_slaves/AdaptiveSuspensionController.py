"""The adaptive controller FMU (FMI 2.0 co-simulation): ``adaptive_suspension_controller.fmi_controller`` says
what it does."""
import sys

# No bytecode written into the FMU's unpacked resources (a temporary folder, of no use later). In a plain C host, 4
# of 4 runs that wrote it aborted at exit ("free(): corrupted unsorted chunks", after fmi2FreeInstance), 0 of 10
# that did not; but other runs without it aborted too (pythonfmu's teardown, layout-dependent: test/fmi_host.c).
sys.dont_write_bytecode = True

from fmi_base import ProjectSlave  # noqa: E402


class AdaptiveSuspensionController(ProjectSlave):
    def make_model(self, parameters):
        # after fmi_base (it chooses the kernels)
        from adaptive_suspension_controller.fmi_controller import ControllerModel
        return ControllerModel(parameters)
