"""Shared conventions of the REMUS-100 path-following stack: topic names, frames, parameter
files, vehicle parameters, message conversions.

Every package imports this one first, so it is where a shell without the workspace's
environment is told so in one line (instead of a traceback from a deeper import): a
Python without the pinned ROS 2 wheels or numpy (not the venv's). A missing ament prefix
(the installed config/) is said by `auv_common.params.config_dir`, where it is needed.
`source scripts/env.sh` (after `make build`) sets all of it up; or prefix one command:
`scripts/env.sh python -m auv_bringup.run`.
"""

import importlib.util as _util
import sys as _sys

SETUP_HINT = ('the workspace environment is not set up. In the repository: `make build`, '
              'then `source scripts/env.sh` (or prefix the command: `scripts/env.sh python '
              '-m ...`).')
_MISSING = [_m for _m in ('numpy', 'rclpy', 'yaml') if _util.find_spec(_m) is None]
if _MISSING:
    print(f'auv: {_sys.executable} has no {", ".join(_MISSING)}: {SETUP_HINT}',
          file=_sys.stderr)
    raise SystemExit(2)
