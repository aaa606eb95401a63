"""The half-car plant FMU (FMI 2.0 co-simulation): ``halfcar_sim.fmi_plant`` says what it does."""
from fmi_base import ProjectSlave


class HalfCarPlant(ProjectSlave):
    def make_model(self, parameters):
        from halfcar_sim.fmi_plant import PlantModel  # after fmi_base (it chooses the kernels)
        return PlantModel(parameters)
