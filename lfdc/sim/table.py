"""The default table top's size, as plain numbers.

:class:`lfdc.sim.scene.TableSpec` takes its defaults from here, and ``lfdc validate`` bounds a
task's lengths by them without building the scene models.
"""

from __future__ import annotations

TABLE_WIDTH_M = 0.80  # the paper's table top, which every scene family is generated on
TABLE_HEIGHT_M = 0.60
