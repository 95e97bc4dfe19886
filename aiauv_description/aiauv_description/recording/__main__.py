"""``python -m aiauv_description.recording recover IN.mcap [OUT.mcap]`` (scripts/recover.sh)."""
import sys

from aiauv_description.recording.recovery import main

sys.exit(main())
