"""The shapes in the repository's data_synthetic/ and the calls that make them (``scripts/make_synthetic.py``)."""

from .shapes import bird, cone, creature, cup, octopus, rounded_box, sphere, star, torus, wheel

#: Files in the repository's data_synthetic/ and the calls that make them.
BUNDLED = {
    "star.off": lambda: star(3),
    "sphere.off": lambda: sphere(3),
    "wheel.off": lambda: wheel(1),
    "torus.off": lambda: torus(2),
    "rounded_box.off": lambda: rounded_box(2),
    "cup.off": lambda: cup(2),
    "octopus.off": lambda: octopus(2),
    "creature.off": lambda: creature(2),
    "bird.off": lambda: bird(2),
    "cone.off": lambda: cone(1),
}
