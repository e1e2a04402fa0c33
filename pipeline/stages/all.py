"""The whole pipeline: every data stage, then every figure and table."""

from pipeline.stages import figures as _figures

CONFIG = _figures.CONFIG
upstream = _figures.upstream
key_extra = _figures.key_extra
compute = _figures.compute
publish = _figures.publish
