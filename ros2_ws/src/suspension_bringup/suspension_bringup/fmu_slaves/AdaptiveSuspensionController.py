"""The adaptive controller FMU (FMI 2.0 co-simulation): ``adaptive_suspension_controller.fmi_controller`` says
what it does."""
from fmi_base import ProjectSlave


class AdaptiveSuspensionController(ProjectSlave):
    def make_model(self, parameters):
        from adaptive_suspension_controller.fmi_controller import ControllerModel  # after fmi_base (the kernels)
        return ControllerModel(parameters)
