"""Monitoring: sources (log replay, live stream), the plugin host, plugins and the `station`
command. Nothing else in the project imports `station`."""
