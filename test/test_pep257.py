# Copyright 2015 Open Source Robotics Foundation, Inc.
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

from pathlib import Path

import pytest

ament_pep257_main = pytest.importorskip(
    'ament_pep257.main', reason='ament_pep257 is not importable (a ROS 2 install has it)')


ROOT = Path(__file__).resolve().parents[1]
PATHS = [str(ROOT / 'rotor_rub_sim' / 'nodes'), str(ROOT / 'launch')]
# the project writes prose docstrings (summary sentences that run on, no closing-quote
# line of their own): the layout codes are not its convention, the content codes are
PROSE_LAYOUT = ['D100', 'D101', 'D102', 'D103', 'D104', 'D105', 'D107', 'D200', 'D205',
                'D209', 'D212', 'D213', 'D400', 'D401', 'D403', 'D415']


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257():
    rc = ament_pep257_main.main(argv=[*PATHS, '--add-ignore', *PROSE_LAYOUT])
    assert rc == 0, 'Found code style errors / warnings'
