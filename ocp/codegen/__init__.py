"""C code generation: the content-hash cache of compiled libraries, the closed-loop kernel
(a generated step driven by a generated C loop), and the standalone export."""
from ocp.codegen.cache import (CACHE_ENV, DEFAULT_FLAGS, Build, BuildError, build, build_cached,
                               cache_directory, compile_cached, find_compiler, generated_source)

__all__ = ["Build", "BuildError", "build", "build_cached", "compile_cached", "generated_source",
           "cache_directory", "find_compiler", "DEFAULT_FLAGS", "CACHE_ENV"]
