# Thin command-line tools: flags, wiring and output only; all logic lives in
# the library. Binaries land in build/bin/.
