"""The trajectory server's swarm deconfliction without ROS: first paths gathered until every
vehicle has one, the first plan put on the graph's clock by one shift for all (which keeps every
distance), and a replan's outcome only for the vehicles it changed, from the switch on."""
# Tolerances: a shift adds the same float64 offset to every piece's start, so positions compared
# at shifted times agree to the rounding of times near 10 s (~2e-15 s) times speeds under
# 2 m/s: 1e-9 m is loose; distances are compared with the same margin.
import numpy as np

from quad_deconfliction.separation_check import check_separation
from quad_trajectory.swarm_plans import SwarmPlans, hold_kind_moving, outcomes, shifted
from quad_world.occupancy import OccupancyMap
from quad_world.world import load_world

SWAP = load_world('swap8')
# Four of the swap's vehicles (every other one), a quick plan.
FOUR = SWAP.vehicles[::2]


def swarm_plans() -> SwarmPlans:
    plans = SwarmPlans([spec.name for spec in FOUR])
    plans.on_map(OccupancyMap.from_world(SWAP, SWAP.resolution, SWAP.margin))
    return plans


def test_the_first_plan_waits_for_every_vehicle_and_starts_them_together():
    plans = swarm_plans()
    ready = [plans.gather(spec.name, spec.start, spec.goals[0]) for spec in FOUR]
    assert ready == [False, False, False, True] and not plans.started
    plan = plans.plan_first()
    changed = plans.start_at(plan, 7.5)
    assert plans.started and not plans.first and set(changed) == {s.name for s in FOUR}
    for spec in FOUR:
        outcome = changed[spec.name]
        assert not outcome.held and outcome.pieces[0][0] == 7.5
        motion = plans.first_plan.vehicles[spec.name].motion
        np.testing.assert_allclose(motion.positions(7.5 + 3.0),
                                   plan.vehicles[spec.name].motion.positions(3.0), atol=1e-9)
        np.testing.assert_allclose(motion.end_point, spec.goals[0], atol=1e-9)
    before = check_separation(list(plan.motions.values()))
    after = check_separation([shifted(m, 7.5) for m in plan.motions.values()])
    assert abs(before.minimum - after.minimum) < 1e-9 and after.separated


def test_a_replan_changes_only_what_it_replanned_from_the_switch():
    plans = swarm_plans()
    for spec in FOUR:
        plans.gather(spec.name, spec.start, spec.goals[0])
    plans.start_at(plans.plan_first(), 0.0)
    motions = plans.first_plan.motions
    first = FOUR[0].name
    # The first vehicle climbs 0.5 m above its goal instead, from 2 s into the flight.
    goal = FOUR[0].goals[0] + np.array([0.0, 0.0, 0.5])
    plan = plans.replan(motions, first, goal, 2.0, changed_map=False)
    changed = outcomes(plan, 2.0)
    assert first in changed and all(p[0] >= 2.0 for o in changed.values() for p in o.pieces)
    assert set(changed) == {n for n, v in plan.vehicles.items() if v.status != 'unchanged'}
    assert not hold_kind_moving(())
    assert hold_kind_moving(changed[first].pieces)  # it moves at the switch
    np.testing.assert_allclose(plan.vehicles[first].motion.end_point, goal, atol=1e-9)
