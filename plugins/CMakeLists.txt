# Plugins built with driftflow and installed into its plugin folder. Each one is also a project
# of its own that builds against an installed driftflow (see plugins/despike/README.md).
add_subdirectory(despike)
add_subdirectory(fixed_gain)
