# Copies lcm-gen's Python type modules (not its package __init__.py) from SRC to DST.
file(GLOB py_types ${SRC}/*_t.py)
file(COPY ${py_types} DESTINATION ${DST})
