# SPDX-License-Identifier: BSD-3-Clause
"""REP-2011 type hashes (RIHS01) computed from ROS 2 .msg definitions.

msg/PKG/TYPE.msg hold the field lines of the ROS 2 interfaces hcd publishes (comments
dropped; constants kept, though they do not enter the hash). The hash is SHA-256 of the
JSON of the type description (the type's fields, then every type it refers to, sorted by
name; default values left out), as rosidl_generator_type_description writes it.

    python3 rihs.py                 # prints TYPE RIHS01_... for every .msg
"""
import hashlib
import json
import pathlib
import re

MSG_DIR = pathlib.Path(__file__).resolve().parent / 'msg'

# FieldType ids (type_description_interfaces/msg/FieldType.msg).
_BASIC = {
    'int8': 2, 'uint8': 3, 'char': 3, 'int16': 4, 'uint16': 5, 'int32': 6, 'uint32': 7,
    'int64': 8, 'uint64': 9, 'float32': 10, 'float64': 11, 'bool': 15, 'byte': 16,
    'string': 17, 'wstring': 18,
}
_NESTED = 1
_ARRAY, _BOUNDED_SEQUENCE, _UNBOUNDED_SEQUENCE = 48, 96, 144
_FIELD = re.compile(r'^(?P<type>[A-Za-z0-9_/]+)(?P<array>\[(?P<size><=)?(?P<n>\d*)\])?\s+'
                    r'(?P<name>[A-Za-z][A-Za-z0-9_]*)(?P<rest>.*)$')


def _type_name(pkg, t):
    """The full name pkg/msg/Type of a field type written Type or pkg/Type in package pkg."""
    other, _, name = t.rpartition('/')
    return f'{other or pkg}/msg/{name}'


def parse(pkg, text):
    """The fields of a .msg text: [(name, type, array kind or None, size)]."""
    fields = []
    for line in text.splitlines():
        line = line.split('#', 1)[0].strip()
        if not line:
            continue
        m = _FIELD.match(line)
        if not m:
            raise ValueError(f'{pkg}: cannot parse "{line}"')
        if m['rest'].lstrip().startswith('='):  # a constant
            continue
        kind = None
        if m['array']:
            kind = 'array' if m['n'] and not m['size'] else ('bounded' if m['n'] else 'unbounded')
        fields.append((m['name'], m['type'], kind, int(m['n'] or 0)))
    return fields


def individual_description(full_name, msg_dir=MSG_DIR):
    """The type's individual description: {type_name, fields} as rosidl serialises it."""
    pkg, _, name = full_name.split('/')
    out = []
    for fname, ftype, kind, n in parse(pkg, (msg_dir / pkg / f'{name}.msg').read_text()):
        if ftype in _BASIC:
            type_id, nested = _BASIC[ftype], ''
        else:
            type_id, nested = _NESTED, _type_name(pkg, ftype)
        type_id += {None: 0, 'array': _ARRAY, 'bounded': _BOUNDED_SEQUENCE,
                    'unbounded': _UNBOUNDED_SEQUENCE}[kind]
        out.append({'name': fname, 'type': {
            'type_id': type_id, 'capacity': n if kind == 'array' else 0,
            'string_capacity': 0, 'nested_type_name': nested}})
    return {'type_name': full_name, 'fields': out}


def type_hash(full_name, msg_dir=MSG_DIR):
    """RIHS01_<sha256 hex> of the ROS 2 type pkg/msg/Type."""
    top = individual_description(full_name, msg_dir)
    seen, queue = {}, [f['type']['nested_type_name'] for f in top['fields']]
    while queue:
        t = queue.pop()
        if t and t not in seen:
            seen[t] = individual_description(t, msg_dir)
            queue.extend(f['type']['nested_type_name'] for f in seen[t]['fields'])
    description = {'type_description': top,
                   'referenced_type_descriptions': [seen[t] for t in sorted(seen)]}
    text = json.dumps(description, ensure_ascii=True, allow_nan=False, indent=None,
                      separators=(', ', ': '), sort_keys=False)
    return 'RIHS01_' + hashlib.sha256(text.encode('utf-8')).hexdigest()


def all_types(msg_dir=MSG_DIR):
    return sorted(f'{p.parent.name}/msg/{p.stem}' for p in msg_dir.glob('*/*.msg'))


if __name__ == '__main__':
    for t in all_types():
        print(t, type_hash(t))
