"""Communication: message encodings, link models, the radio channel, fault schedules."""
