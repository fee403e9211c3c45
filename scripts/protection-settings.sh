# The chapter 6 evidence's robot settings, shared by protection-evidence.sh (the exploratory runs)
# and protection-confirmation.sh (the pre-registered ones), which must run the same experiment:
# 15 + 15 robots, 10 cycles, 5 % of the body muscle (the engine's defaults are the seed's 25 + 25,
# 20 cycles and 5 % of the grid muscle), in the model those runs had: the mid frame (`voxelyze`
# until 2026-12-24).
protection_settings=(robot --engine es --population 30 --min-fill 0.1 --min-muscle 0.05 --min-muscle-grid 0 --cycles 10
                     --physics voxelyze-mid-frame --quiet)
