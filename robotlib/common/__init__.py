"""The base layer every package may import (vision too): the error hierarchy and exit codes
(`errors`), outputs that never destroy anything (`output_files`) and bounded, checked reading of
input files (`input_files`). It imports nothing of ours but itself."""
