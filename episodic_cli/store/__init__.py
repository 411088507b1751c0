"""Files on disk: strict YAML reading, cell files, crash-safe writes.

Strict YAML is read by yamlio (reading a file, with every name of the reading layer), over
file_errors (FileError and its collector), yaml_nodes (the tree, with positions), yaml_core
(the 1.2 core schema's scalars), yaml_schema (typed values out of nodes, with errors), the
composer yaml_parse (PyYAML) and parse_cache (trees kept between commands).
"""
