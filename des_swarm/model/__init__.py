"""The paper's models: geometry, maps, control laws, targeting, recognition, circumnavigation."""
