"""The shipped scene worlds (config/worlds/swap8.json, swap8_pillar.json, door8.json) are the
tests' scenes: the same room, blocks, vehicles, starts and goals, and the same map settings."""
import numpy as np
import pytest

from quad_world.world import load_world
from tests.quad_deconfliction import scenes

SHIPPED = {'swap8': scenes.swap(8), 'swap8_pillar': scenes.swap(8, pillar=True),
           'door8': scenes.door(4)}


@pytest.mark.parametrize('name', sorted(SHIPPED))
def test_a_shipped_scene_is_the_tests_scene(name):
    world, scene = load_world(name), SHIPPED[name]
    np.testing.assert_array_equal(world.bounds, scene.world.bounds)
    assert [b.extents.tolist() for b in world.blocks] == [
        b.extents.tolist() for b in scene.world.blocks]
    assert (world.resolution, world.margin) == (scenes.MAP_RESOLUTION_M, scenes.MAP_MARGIN_M)
    assert [spec.name for spec in world.vehicles] == [r.name for r in scene.requests]
    for spec, request in zip(world.vehicles, scene.requests):
        # Written to 6 decimals (the circle's points are irrational): within 5e-7 m.
        np.testing.assert_allclose(spec.start, request.start, atol=5e-7)
        np.testing.assert_allclose(spec.goals[-1], request.goal, atol=5e-7)
        assert len(spec.goals) == 1
