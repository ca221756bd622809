"""The house: every package's modules import only packages its package.xml declares, and
no import cycle exists between modules or between packages (function-level imports
included); every function of src/ and scripts/ is short enough to read whole (under 60
lines)."""

import ast
import os
import re
import xml.etree.ElementTree as ET

SRC = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), 'src')
# Our packages: the Python ones (ament_python, their modules in src/<pkg>/<pkg>/) and the
# generated interface ones (ament_cmake: src/tf2_msgs), which others import and declare.
ALL_PACKAGES = sorted(p for p in os.listdir(SRC)
                      if os.path.isfile(os.path.join(SRC, p, 'package.xml')))
PACKAGES = [p for p in ALL_PACKAGES if os.path.isfile(os.path.join(SRC, p, 'setup.py'))]


def module_imports():
    """{module: set of our modules it imports} over src/*/<pkg>/*.py."""
    graph = {}
    for package in PACKAGES:
        folder = os.path.join(SRC, package, package)
        for name in sorted(os.listdir(folder)):
            if not name.endswith('.py'):
                continue
            module = f'{package}.{name[:-3]}'.removesuffix('.__init__')
            tree = ast.parse(open(os.path.join(folder, name)).read())
            found = set()
            for node in ast.walk(tree):
                if isinstance(node, ast.Import):
                    found.update(a.name for a in node.names)
                elif isinstance(node, ast.ImportFrom) and node.module:
                    found.add(node.module)
                    found.update(f'{node.module}.{a.name}' for a in node.names)
            graph[module] = {m for m in found if m.split('.')[0] in ALL_PACKAGES}
    modules = set(graph)
    return {m: {d for d in deps if (d in modules or d.split('.')[0] not in PACKAGES) and d != m}
            for m, deps in graph.items()}


def cycle(graph):
    """One cycle of a directed graph as a list of nodes, or None."""
    state = {}

    def visit(node, trail):
        state[node] = 'open'
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 'open':
                return trail[trail.index(nxt):] + [nxt]
            if nxt not in state:
                found = visit(nxt, trail + [nxt])
                if found:
                    return found
        state[node] = 'done'
        return None

    for node in sorted(graph):
        if node not in state:
            found = visit(node, [node])
            if found:
                return found
    return None


def package_imports():
    graph = {p: set() for p in PACKAGES}
    for module, deps in module_imports().items():
        graph[module.split('.')[0]].update(d.split('.')[0] for d in deps)
    return {p: deps - {p} for p, deps in graph.items()}


def test_split_packages_exist():
    assert {'auv_bag', 'auv_eval', 'auv_batch', 'auv_bringup'} <= set(PACKAGES)
    assert set(ALL_PACKAGES) - set(PACKAGES) == {'tf2_msgs'}


def test_no_module_import_cycle():
    assert cycle(module_imports()) is None, cycle(module_imports())


def test_no_package_import_cycle():
    assert cycle(package_imports()) is None, cycle(package_imports())


def test_package_xml_declares_every_package_imported():
    for package, deps in package_imports().items():
        xml = ET.parse(os.path.join(SRC, package, 'package.xml')).getroot()
        declared = {e.text for e in xml if e.tag in ('exec_depend', 'depend')}
        assert deps <= declared, f'{package} imports {sorted(deps - declared)} undeclared'


def top_level_imports(package):
    """The top-level names every module of `package` imports (function-level included)."""
    folder = os.path.join(SRC, package, package)
    names = set()
    for name in sorted(os.listdir(folder)):
        if name.endswith('.py'):
            for node in ast.walk(ast.parse(open(os.path.join(folder, name)).read())):
                if isinstance(node, ast.Import):
                    names.update(a.name.split('.')[0] for a in node.names)
                elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
                    names.add(node.module.split('.')[0])
    return names


def is_ros_package(name):
    """Whether `name` is a ROS 2 package of the environment (its share/<name>/package.xml
    under an AMENT_PREFIX_PATH prefix), or one of launch's, whose PyPI wheels install
    no package.xml."""
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    return name in ('launch', 'launch_ros', 'launch_xml') or any(
        os.path.isfile(os.path.join(p, 'share', name, 'package.xml')) for p in prefixes)


def test_package_xml_declares_every_ros_package_imported():
    """A ROS package a module imports (rclpy, ament_index_python, a message package...)
    is an exec_depend of its package.xml: rosdep and a colcon build of a subset read it."""
    assert is_ros_package('rclpy') and is_ros_package('nav_msgs')
    assert not is_ros_package('numpy')
    for package in PACKAGES:
        xml = ET.parse(os.path.join(SRC, package, 'package.xml')).getroot()
        declared = {e.text for e in xml if e.tag in ('exec_depend', 'depend')}
        ros = {n for n in top_level_imports(package) if n not in PACKAGES and is_ros_package(n)}
        assert ros <= declared, f'{package}/package.xml lacks {sorted(ros - declared)}'


def test_each_job_has_its_package():
    """Where a bag is written, where a metric is defined, where a batch runs."""
    modules = module_imports()
    assert {'auv_bag.bag_writer', 'auv_bag.recorder_node', 'auv_bag.bag_reader',
            'auv_bag.replay', 'auv_bag.reindex'} <= set(modules)
    assert {'auv_eval.metrics', 'auv_eval.compare', 'auv_eval.figures'} <= set(modules)
    assert {'auv_batch.batch', 'auv_batch.montecarlo'} <= set(modules)
    assert not any(m.startswith('auv_bringup.') and m.split('.')[1].startswith(('bag_', 'metrics'))
                   for m in modules)


# The layering: what each package may import of ours. The vehicle's description (its
# parameters, equations and propeller law: auv_common.vehicle, .vehicle_model,
# .decoupled_model, .propeller) is at the bottom, so that the packages that run on a real
# vehicle (path, guidance, autopilot) use it without the simulator (auv_dynamics), and
# the simulator knows nothing of them.
ONBOARD = ('auv_path', 'auv_guidance', 'auv_controller')
LAYERS = {
    'auv_common': set(),
    'auv_path': {'auv_common'},
    'auv_guidance': {'auv_common', 'auv_path'},
    'auv_controller': {'auv_common'},
    'auv_dynamics': {'auv_common'},
    'auv_bag': {'auv_common'},
    'auv_eval': {'auv_common', 'auv_bag', 'auv_path'},
    'auv_ident': {'auv_common', 'auv_bag', 'auv_dynamics', 'auv_path'},
    'auv_bringup': {'auv_common', 'auv_bag', 'auv_path', 'auv_guidance', 'auv_controller',
                    'auv_dynamics', 'auv_eval', 'auv_ident', 'tf2_msgs'},
    'auv_batch': {'auv_common', 'auv_bag', 'auv_path', 'auv_guidance', 'auv_controller',
                  'auv_dynamics', 'auv_eval', 'auv_bringup'},
}
DESCRIPTION = ('auv_common.vehicle', 'auv_common.vehicle_model', 'auv_common.decoupled_model',
               'auv_common.propeller')
# The nodes that run on a real vehicle (the path, guidance and autopilot, the
# identification's manoeuvres and the recorder).
ONBOARD_NODES = ('auv_path.path_node', 'auv_guidance.guidance_node',
                 'auv_controller.autopilot_node', 'auv_ident.maneuvers_node',
                 'auv_bag.recorder_node')


def test_every_package_has_its_layer():
    assert set(LAYERS) == set(PACKAGES)


def test_each_package_imports_only_its_layers():
    for package, deps in package_imports().items():
        assert deps <= LAYERS[package], \
            f'{package} imports {sorted(deps - LAYERS[package])}, outside its layers'


def test_onboard_packages_need_no_simulator():
    """A path, guidance or autopilot node on a real vehicle needs no plant package: none
    of their modules imports auv_dynamics (function-level imports included), and no
    package.xml of theirs declares it."""
    for module, deps in module_imports().items():
        if module.split('.')[0] in ONBOARD:
            assert not any(d.split('.')[0] == 'auv_dynamics' for d in deps), module
    for package in ONBOARD:
        xml = ET.parse(os.path.join(SRC, package, 'package.xml')).getroot()
        assert 'auv_dynamics' not in {e.text for e in xml}, package


def loaded(graph, module):
    """Every module of ours that importing `module` may load (function-level imports
    included)."""
    seen, todo = set(), [module]
    while todo:
        for dep in graph.get(todo.pop(), ()):
            if dep not in seen:
                seen.add(dep)
                todo.append(dep)
    return seen


def test_onboard_nodes_load_no_simulator():
    graph = module_imports()
    for node in ONBOARD_NODES:
        assert node in graph, node
        simulator = sorted(m for m in loaded(graph, node) if m.split('.')[0] == 'auv_dynamics')
        assert not simulator, f'{node} loads {simulator}'


def test_vehicle_description_is_pure():
    """The vehicle's description imports of ours only itself, auv_common.angles and the
    parameter schema (its Specs; the schema imports only the error type): no ROS node, no
    simulator."""
    modules = module_imports()
    pure = {'auv_common.angles', 'auv_common.schema', 'auv_common.errors'}
    assert modules['auv_common.schema'] - set(PACKAGES) <= {'auv_common.errors'}
    for module in DESCRIPTION:
        ours = modules[module] - set(PACKAGES)      # 'from auv_common import propeller'
        assert ours <= set(DESCRIPTION) | pure, (module, ours)


# The propeller law's forms (thrust or torque coefficient times the speed, rpm <-> rad/s)
# outside auv_common.propeller: the law is written there once.
_PROPELLER_FORMS = re.compile(r'K_[TQ]\s*\*|\*\s*abs\(n\)|math\.pi\s*/\s*60|60(\.0)?\s*/\s*\(2')


def test_propeller_law_written_once():
    own = os.path.join(SRC, 'auv_common', 'auv_common', 'propeller.py')
    for package in PACKAGES:
        folder = os.path.join(SRC, package, package)
        for name in sorted(os.listdir(folder)):
            path = os.path.join(folder, name)
            if name.endswith('.py') and path != own:
                for number, line in enumerate(open(path), 1):
                    code = line.split('#')[0]
                    assert not _PROPELLER_FORMS.search(code), f'{path}:{number}: {line.strip()}'



# Functions short enough to read whole: each under this many lines (its def to its last
# line, docstring included); a longer one is split into named pieces.
MAX_FUNCTION_LINES = 60


def python_files():
    """Every .py file of src/ (the packages' modules, setup.py files, launch files) and
    of scripts/."""
    found = []
    for root in (SRC, os.path.join(os.path.dirname(SRC), 'scripts')):
        for folder, subfolders, names in os.walk(root):
            subfolders[:] = sorted(d for d in subfolders if d != '__pycache__')
            found += [os.path.join(folder, n) for n in sorted(names) if n.endswith('.py')]
    return found


def long_functions(text, limit=MAX_FUNCTION_LINES):
    """'function (N lines)' of each function of the Python source `text` (methods and
    nested functions as Class.method, outer.inner) of `limit` lines or more."""
    found = []

    def visit(node, prefix):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                name = prefix + child.name
                lines = child.end_lineno - child.lineno + 1
                if not isinstance(child, ast.ClassDef) and lines >= limit:
                    found.append(f'{name} ({lines} lines)')
                visit(child, name + '.')
            else:
                visit(child, prefix)

    visit(ast.parse(text), '')
    return found


def test_the_length_check_names_what_it_should():
    """A function of 60 lines is named (a method, a nested function too); one of 59 is
    not."""
    body = ''.join(f'    x = {i}\n' for i in range(MAX_FUNCTION_LINES - 2))
    indented = body.replace('    ', '        ')
    cases = [
        ('def f():\n    """Doc."""\n' + body, ['f (60 lines)']),
        ('def f():\n' + body, []),
        ('class A:\n    def m(self):\n        """Doc."""\n' + indented, ['A.m (60 lines)']),
        ('def f():\n    def g():\n        """Doc."""\n' + indented,
         ['f (61 lines)', 'f.g (60 lines)']),
    ]
    for text, expected in cases:
        assert long_functions(text) == expected, text.splitlines()[:2]


def test_every_function_is_short_enough_to_read_whole():
    root = os.path.dirname(SRC)
    offenders = [f'{os.path.relpath(path, root)}:{function}' for path in python_files()
                 for function in long_functions(open(path).read())]
    assert not offenders, (f'functions of {MAX_FUNCTION_LINES} lines or more (split them '
                           'into named pieces): ' + '; '.join(offenders))
