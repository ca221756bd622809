"""Read a ROS 2 launch file in the XML format (the subset the project's launch file uses)
into the node processes it starts: what ``ros2 launch`` does with it, for machines
without the launch packages (ROS2_ON_PYPI.md). The runner starts the graph from the
same file (share/auv_bringup/launch/path_following.launch.xml) that users give to
``ros2 launch`` on a full Jazzy install.

Supported, with the meaning of ros2/launch and launch_ros (Jazzy):
- ``<launch>``: the root; ``<arg name default description>``: an argument (a value given
  to `read_launch_file` wins over the default; no default: it must be given);
- ``<group>`` (scoped, with ``if``/``unless``), ``<push-ros-namespace namespace>``;
- ``<node pkg exec name namespace launch-prefix output if unless>`` with children
  ``<param from>`` (a parameter file), ``<param name value>`` (values read as YAML, as
  launch_ros does; consecutive ones go into one parameter file keyed by the node's full
  name, as launch_ros writes them) and ``<remap from to>``;
- ``<node on_exit="shutdown">``: when that process ends, the launch ends (every other
  node is stopped; `NodeLaunch.on_exit`);
- substitutions ``$(var NAME)``, ``$(find-pkg-share PKG)``, ``$(env NAME [DEFAULT])``,
  ``$(if COND THEN [ELSE])``, ``$(equals A B)``, ``$(not-equals A B)`` in attribute
  values, nested, with arguments quoted '...' or "..." as launch's grammar has them;
  conditions true/false/1/0 (any case).
Anything else (an element, an attribute, a substitution) is a LaunchFileError naming it,
not silently ignored.
"""

import math
import os
import re
import shlex
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from xml.parsers import expat

import yaml
from ament_index_python.packages import get_package_share_directory

from auv_common.files import FileProblem, read_bounded


class LaunchFileError(ValueError):
    """The launch file cannot be used as it is: the message names the file and what."""


@dataclass
class NodeLaunch:
    """One node the launch file starts."""

    package: str
    executable: str
    name: str
    namespace: str                                # absolute, '/' for none
    parameters: list = field(default_factory=list)  # in order: ('file', path) | ('values', {})
    remaps: list = field(default_factory=list)      # (from, to)
    prefix: list = field(default_factory=list)      # launch-prefix, split as a shell does
    on_exit: str = ''                               # 'shutdown': its end ends the launch

    @property
    def full_name(self):
        return f'{self.namespace.rstrip("/")}/{self.name}'

    def ros_arguments(self, values_file_for):
        """The --ros-args of the command line: name, namespace, parameter files in order
        (`values_file_for(node, values)` writes a name/value group and returns its
        path), remappings."""
        args = ['--ros-args', '-r', f'__node:={self.name}', '-r', f'__ns:={self.namespace}']
        for kind, item in self.parameters:
            path = item if kind == 'file' else values_file_for(self, item)
            args += ['--params-file', str(path)]
        for source, target in self.remaps:
            args += ['-r', f'{source}:={target}']
        return args


_KIND = re.compile(r'[A-Za-z][A-Za-z0-9_-]*')
_TRUE, _FALSE = ('true', '1'), ('false', '0')
_ATTRIBUTES = {
    'launch': set(), 'arg': {'name', 'default', 'description'},
    'group': {'if', 'unless', 'scoped'}, 'push-ros-namespace': {'namespace'},
    'node': {'pkg', 'exec', 'name', 'namespace', 'launch-prefix', 'output', 'if', 'unless',
             'on_exit'},
    'param': {'from', 'name', 'value'}, 'remap': {'from', 'to'},
}


def read_launch_file(path, arguments=None, find_package_share=None):
    """The NodeLaunch list (in start order) of the launch file at `path` with the
    arguments {name: text}. LaunchFileError for anything it cannot use."""
    if find_package_share is None:
        find_package_share = get_package_share_directory
    root = parse_launch_xml(path)
    reader = _Reader(str(path), dict(arguments or {}), find_package_share)
    if root.tag != 'launch':
        raise LaunchFileError(f'{path}: the root element must be <launch>, got <{root.tag}>')
    nodes = reader.children(root, namespace='/')
    unused = sorted(set(reader.given) - set(reader.declared))
    if unused:
        raise LaunchFileError(f'{path}: unknown launch argument(s) {unused} (the file '
                              f'declares {sorted(reader.declared)})')
    return nodes


# Bounds of what the reader parses (the project's launch file: 4 kB, 4 levels).
MAX_LAUNCH_BYTES = 1024 * 1024
MAX_LAUNCH_DEPTH = 32


def parse_launch_xml(path):
    """The root element of the launch file at `path`. LaunchFileError naming the file
    when it is not a regular file (a FIFO is refused without waiting for a writer), has
    more than MAX_LAUNCH_BYTES, is not well-formed XML, nests elements deeper than
    MAX_LAUNCH_DEPTH, or has a document type declaration (a <!DOCTYPE>, hence entity
    declarations: no entity expansion, no external entity is ever read). The whole
    file goes to expat at once: a long token is scanned once (fed in pieces, expat
    scans it again with each piece: quadratic)."""
    try:
        data = read_bounded(path, MAX_LAUNCH_BYTES, 'a launch file')
    except FileProblem as error:
        raise LaunchFileError(str(error)) from None
    builder = ET.TreeBuilder()
    depth = [0]

    def refuse(what):
        raise LaunchFileError(f'{path}: line {parser.CurrentLineNumber}: {what}')

    def start(tag, attributes):
        depth[0] += 1
        if depth[0] > MAX_LAUNCH_DEPTH:
            refuse(f'elements nested deeper than {MAX_LAUNCH_DEPTH} levels')
        builder.start(tag, attributes)

    def end(tag):
        depth[0] -= 1
        builder.end(tag)

    parser = expat.ParserCreate()
    parser.StartDoctypeDeclHandler = lambda *_: refuse(
        '<!DOCTYPE> not supported (no document type, no entity declarations)')
    parser.EntityDeclHandler = lambda *_: refuse('entity declarations not supported')
    parser.ExternalEntityRefHandler = lambda *_: refuse('external entities not supported')
    parser.StartElementHandler = start
    parser.EndElementHandler = end
    try:
        parser.Parse(data, True)
    except expat.ExpatError as error:
        raise LaunchFileError(f'{path}: not well-formed XML: '
                              f'{expat.ErrorString(error.code)} (line {error.lineno}, '
                              f'column {error.offset})') from None
    return builder.close()


class _Reader:
    def __init__(self, path, given, find_package_share):
        self.path = path
        self.given = given
        self.values = {}
        self.declared = []
        self.find_package_share = find_package_share

    def fail(self, where, text):
        raise LaunchFileError(f'{self.path}: {where}: {text}')

    # --- Attributes and substitutions ---
    def check_attributes(self, element):
        allowed = _ATTRIBUTES.get(element.tag)
        if allowed is None:
            self.fail(f'<{element.tag}>', 'element not supported here')
        unknown = sorted(set(element.attrib) - allowed)
        if unknown:
            self.fail(f'<{element.tag}>', f'attribute(s) {unknown} not supported')

    def substitute(self, text, where):
        return _Template(text, lambda source, kind, rest: self.evaluate(
            source, kind, rest, where), lambda why: self.fail(where, why)).expand()

    def truth(self, text, where, what):
        text = text.strip().lower()
        if text not in _TRUE + _FALSE:
            self.fail(where, f'{what}={text!r}: a condition must be true or false')
        return text in _TRUE

    def evaluate(self, source, kind, rest, where):
        """The value of the substitution `source` ($(kind rest...), its arguments
        expanded)."""
        if not kind:
            self.fail(where, 'empty substitution $()')
        if kind == 'if' and len(rest) in (2, 3):
            return rest[1] if self.truth(rest[0], where, '$(if)') else (
                rest[2] if len(rest) == 3 else '')
        if kind in ('equals', 'not-equals') and len(rest) == 2:
            return 'true' if _equal(*rest) == (kind == 'equals') else 'false'
        if kind == 'var' and len(rest) == 1:
            if rest[0] not in self.values:
                self.fail(where, f'$(var {rest[0]}): no such launch argument')
            return self.values[rest[0]]
        if kind == 'find-pkg-share' and len(rest) == 1:
            try:
                return self.find_package_share(rest[0])
            except Exception as error:  # noqa: BLE001 - ament's own error, in one line
                self.fail(where, f'$(find-pkg-share {rest[0]}): {error}')
        if kind == 'env' and len(rest) in (1, 2):
            value = os.environ.get(rest[0], rest[1] if len(rest) == 2 else None)
            if value is None:
                self.fail(where, f'$(env {rest[0]}): not set and no default')
            return value
        self.fail(where, f'substitution {source} not supported')

    def attribute(self, element, name, where, default=None):
        if name not in element.attrib:
            if default is None:
                self.fail(where, f'attribute {name!r} is required')
            return default
        return self.substitute(element.attrib[name], where)

    def condition(self, element, where):
        """Whether the element's if/unless lets it run."""
        run = True
        for key, wanted in (('if', True), ('unless', False)):
            if key in element.attrib:
                text = self.substitute(element.attrib[key], where).strip().lower()
                if text not in _TRUE + _FALSE:
                    self.fail(where, f'{key}={text!r}: a condition must be true or false')
                run = run and ((text in _TRUE) == wanted)
        return run

    # --- Elements ---
    def children(self, parent, namespace):
        nodes = []
        for element in parent:
            self.check_attributes(element)
            where = f'<{element.tag}>'
            if element.tag == 'arg':
                self.arg(element)
            elif element.tag == 'group':
                if self.condition(element, where):
                    nodes += self.children(element, namespace)
            elif element.tag == 'push-ros-namespace':
                pushed = self.attribute(element, 'namespace', where).strip('/')
                namespace = f'{namespace.rstrip("/")}/{pushed}' if pushed else namespace
            elif element.tag == 'node':
                node = self.node(element, namespace)
                if node is not None:
                    nodes.append(node)
            else:
                self.fail(where, 'element not supported here')
        return nodes

    def arg(self, element):
        name = element.attrib.get('name')
        if not name:
            self.fail('<arg>', 'attribute name is required')
        self.declared.append(name)
        if name in self.given:
            self.values[name] = str(self.given[name])
        elif 'default' in element.attrib:
            self.values[name] = self.substitute(element.attrib['default'], f'<arg {name}>')
        else:
            self.fail(f'<arg {name}>', 'no default and not given')

    def node(self, element, namespace):
        where = f'<node exec={element.attrib.get("exec", "?")!r}>'
        if not self.condition(element, where):
            return None
        package = self.attribute(element, 'pkg', where)
        executable = self.attribute(element, 'exec', where)
        own = self.attribute(element, 'namespace', where, default='').strip('/')
        if own:
            namespace = f'{namespace.rstrip("/")}/{own}'
        node = NodeLaunch(package, executable, self.attribute(element, 'name', where,
                                                              default=executable),
                          namespace or '/',
                          prefix=shlex.split(self.attribute(element, 'launch-prefix', where,
                                                            default='')))
        if 'on_exit' in element.attrib:
            if element.attrib['on_exit'] != 'shutdown':
                self.fail(where, f'on_exit={element.attrib["on_exit"]!r}: only "shutdown" '
                                 '(the launch ends with this process) is supported')
            node.on_exit = 'shutdown'
        values = None
        for child in element:
            self.check_attributes(child)
            if child.tag == 'param' and 'from' in child.attrib:
                node.parameters.append(('file', self.attribute(child, 'from', where)))
                values = None
            elif child.tag == 'param':
                name = self.attribute(child, 'name', where)
                text = self.attribute(child, 'value', where)
                if values is None:
                    values = {}
                    node.parameters.append(('values', values))
                try:
                    values[name] = yaml.safe_load(text) if text != '' else ''
                except yaml.YAMLError as error:
                    self.fail(where, f'param {name}: value {text!r} is not YAML: {error}')
            elif child.tag == 'remap':
                node.remaps.append((self.attribute(child, 'from', where),
                                    self.attribute(child, 'to', where)))
            else:
                self.fail(where, f'<{child.tag}> not supported in a node')
        return node


def _equal(left, right):
    """launch's $(equals): booleans (true/false/1/0) and numbers by value, else text."""
    truths = _TRUE + _FALSE
    if left.lower() in truths and right.lower() in truths:
        return (left.lower() in _TRUE) == (right.lower() in _TRUE)
    try:
        return math.isclose(float(left), float(right))
    except ValueError:
        return left == right


class _Template:
    """An attribute value with substitutions, expanded as launch's frontend grammar reads
    it (share/launch/frontend/grammar.lark): text and ``$(kind ARG ...)``, the
    arguments separated by one space, each plain (no space, quote or parenthesis) or
    quoted '...' / "...", each holding substitutions of its own. `evaluate(source,
    kind, args)` gives a substitution's value; `fail(why)` raises."""

    def __init__(self, text, evaluate, fail):
        self.text, self.i = text, 0
        self.evaluate, self.fail = evaluate, fail

    def at_substitution(self):
        return self.text.startswith('$(', self.i)

    def expand(self):
        out = []
        while self.i < len(self.text):
            if self.at_substitution():
                out.append(self.substitution())
            else:
                out.append(self.text[self.i])
                self.i += 1
        return ''.join(out)

    def substitution(self):
        start = self.i
        self.i += 2
        match = _KIND.match(self.text, self.i)
        kind = match.group(0) if match else ''
        self.i += len(kind)
        args = []
        while self.text.startswith(' ', self.i):
            self.i += 1
            args.append(self.argument())
        if not self.text.startswith(')', self.i):
            self.fail(f'substitution {self.text[start:]!r}: no closing ")" where expected '
                      f'(character {self.i + 1})')
        self.i += 1
        return self.evaluate(self.text[start:self.i], kind, args)

    def argument(self):
        quote = self.text[self.i:self.i + 1]
        if quote in ('"', "'"):
            self.i += 1
        else:
            quote = ''
        out = []
        while True:
            if self.i >= len(self.text):
                if quote:
                    self.fail(f'unterminated {quote} in {self.text!r}')
                break
            if self.at_substitution():
                out.append(self.substitution())
            elif (self.text[self.i] == quote if quote else self.text[self.i] in ' ()\'"'):
                break
            else:
                out.append(self.text[self.i])
                self.i += 1
        self.i += len(quote)
        return ''.join(out)


def write_values_file(directory, node, values):
    """A name/value group of `node` as a ROS 2 parameter file keyed by the node's full
    name (what launch_ros writes for a node whose name and namespace are given)."""
    os.makedirs(directory, exist_ok=True)
    index = len([f for f in os.listdir(directory) if f.startswith(node.name + '.')])
    path = os.path.join(directory, f'{node.name}.{index}.params.yaml')
    with open(path, 'w', encoding='utf-8') as stream:
        yaml.safe_dump({node.full_name: {'ros__parameters': values}}, stream)
    return path


def launch_file_path(name='path_following.launch.xml'):
    """The installed launch file of auv_bringup (share/auv_bringup/launch/<name>)."""
    return os.path.join(get_package_share_directory('auv_bringup'), 'launch', name)
