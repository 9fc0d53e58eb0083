"""Several vehicles in one world on one simulated clock (pure).

`step(now_us)` runs every vehicle's physics step to the same simulated instant, then checks their
boxes against each other (sim/quadrotor/fleet_contact.py): a contact is a crash for both, decided
within the step it happens in, each vehicle's crash naming the other. One vehicle is a fleet of one.
"""

from collections.abc import Sequence

from autopilot.vehicle import Vehicle
from sim.quadrotor.fleet_contact import touching_pairs


def vehicle_name(instance: int) -> str:
    """How a crash report names the other vehicle: "Crash: the vehicle hit the vehicle of instance 171" (50
    characters: one STATUSTEXT; its system id is the instance + 1)."""
    return f"the vehicle of instance {instance}"


class Fleet:
    def __init__(self, vehicles: Sequence[Vehicle], instances: Sequence[int]) -> None:
        if len(vehicles) != len(instances):
            raise ValueError(f"{len(vehicles)} vehicles for {len(instances)} instances")
        self.vehicles = tuple(vehicles)
        self._names = tuple(vehicle_name(i) for i in instances)
        self._half_extents_m = tuple(v.sim.params.box_half_extents_m for v in vehicles)

    def step(self, now_us: int) -> None:
        for vehicle in self.vehicles:
            vehicle.step(now_us)
        if len(self.vehicles) > 1:
            sims = [vehicle.sim for vehicle in self.vehicles]
            for i, j in touching_pairs([sim.state.pos_ned_m for sim in sims], self._half_extents_m):
                sims[i].collide(self._names[j])
                sims[j].collide(self._names[i])
