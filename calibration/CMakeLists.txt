# splitprint::calibration: overhang gauge generation and θcrit measurement (later issue).
