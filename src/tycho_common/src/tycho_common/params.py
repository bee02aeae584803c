"""ROS parameters declared once per node: name, default, type, meaning, check.

A node lists its parameters as a tuple of `Param`; `read_params` reads them all in one place (through
any `get_param(name, default)` callable, e.g. rospy.get_param on '~name'), converts and validates them,
and raises ParameterError with one line naming the parameter and what was expected. `params_help`
renders the same list for `--help`.
"""
import collections

Param = collections.namedtuple('Param', 'name default kind doc check')
Param.__new__.__defaults__ = (None,)
Param.__doc__ = """name, default value, kind (bool, int, float, str, list or dict), one-line meaning,
and optional check(value) returning an error text or None."""


class ParameterError(ValueError):
    """A parameter with a value of the wrong type or out of range."""


def _convert(spec, value):
    kind = spec.kind
    if kind is bool:
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.lower() in ('true', 'false'):
            return value.lower() == 'true'
    elif kind is int:
        if not isinstance(value, bool) and isinstance(value, (int, float)) and int(value) == value:
            return int(value)
    elif kind is float:
        if not isinstance(value, bool) and isinstance(value, (int, float)):
            return float(value)
    elif kind is str:
        if isinstance(value, str):
            return value
    elif kind in (list, dict):
        if isinstance(value, kind):
            return value
    raise ParameterError('parameter %s = %r: expected %s (%s)' % (spec.name, value, kind.__name__, spec.doc))


def read_params(specs, get_param):
    """{name: value} for every Param in `specs`, read with get_param(name, default)."""
    values = {}
    for spec in specs:
        value = _convert(spec, get_param(spec.name, spec.default))
        problem = spec.check(value) if spec.check else None
        if problem:
            raise ParameterError('parameter %s = %r: %s' % (spec.name, value, problem))
        values[spec.name] = value
    return values


def params_help(specs, prefix='~'):
    """Text listing the parameters, their defaults and meanings."""
    return '\n'.join('  %s%s (%s, default %r): %s' % (prefix, s.name, s.kind.__name__, s.default, s.doc)
                     for s in specs)


def positive(value):
    return None if value > 0 else 'must be > 0'


def non_negative(value):
    return None if value >= 0 else 'must be >= 0'


def one_of(*choices):
    def check(value):
        return None if value in choices else 'must be one of %s' % ', '.join(map(str, choices))
    return check


def print_help_if_asked(argv, doc, specs):
    """For a node's `--help` / `-h`: prints its docstring and parameter list, then exits."""
    if '--help' in argv or '-h' in argv:
        print(doc.rstrip() + '\n\nParameters:\n' + params_help(specs))
        raise SystemExit(0)


def read_node_params(specs, get_param, log_fatal):
    """read_params through the node's private namespace; a bad value is one fatal line, exit 2."""
    try:
        return read_params(specs, lambda name, default: get_param('~' + name, default))
    except ParameterError as error:
        log_fatal(str(error))
        raise SystemExit(2)
