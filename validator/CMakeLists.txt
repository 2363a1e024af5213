# Placeholder until its issue: says so and exits 2.
add_executable(validator main.c)
