# Compiled targets (parakin::io: model files).
