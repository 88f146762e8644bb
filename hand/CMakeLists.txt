# Hand models, kinematics, hand pose from contacts, collision (FCL), occupancy (OctoMap).
raygrasp_module(hand)
target_link_libraries(raygrasp_hand PUBLIC raygrasp::geometry)
