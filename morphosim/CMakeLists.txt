# morphosim: the whole job (sampler -> trainer -> validator -> optimizer) in one
# command; runs the stage programs of this build tree as child processes.
add_executable(morphosim main.c)
target_link_libraries(morphosim PRIVATE msk)
# The stage programs it runs, so `cmake --build build --target morphosim` is enough.
add_dependencies(morphosim sampler trainer validator optimizer)
