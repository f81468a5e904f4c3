# Copyright 2017 Open Source Robotics Foundation, Inc.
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

ament_flake8_main = pytest.importorskip(
    'ament_flake8.main', reason='ament_flake8 is not importable (a ROS 2 install has it)')

ROOT = Path(__file__).resolve().parents[1]
# the project's style (double quotes, prose docstrings, imports grouped by layer) is in
# setup.cfg [flake8]; checked: the ROS-facing code (nodes, launch files)
CONFIG = ROOT / 'setup.cfg'
PATHS = [str(ROOT / 'rotor_rub_sim' / 'nodes'), str(ROOT / 'launch')]


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8():
    rc, errors = ament_flake8_main.main_with_errors(argv=['--config', str(CONFIG), *PATHS])
    assert rc == 0, \
        'Found %d code style errors / warnings:\n' % len(errors) + \
        '\n'.join(errors)
