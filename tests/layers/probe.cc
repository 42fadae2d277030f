// The one source of the layer probe targets (tests/layers/CMakeLists.txt), which are never built:
// check_layers.sh compiles one #include at a time with a probe's include directories.
